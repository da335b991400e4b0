"""The rigid vehicle's train motion (models/vehicle_rigid/native/rigid.c).

- the same positions and speeds as the vehicle_track model's speed profile, bit for bit (two
  implementations of one closed form: C here, Python there), with and without a ramp;
- kinematics known independently: at constant speed X = x0 + v tau; over a ramp the distance is
  (v_target^2 - v0^2) / (2 a) and the speed is continuous at both ends of it.
The EN 50318 runs through it repeat, bit for bit, the engine reference recorded with the
vehicle_track FMU on a perfect track (tests/verification/test_engine_bit_identity.py).
"""
from __future__ import annotations

import numpy as np
import pytest

from models.common.params import ConfigError
from models.vehicle_rigid.native_core import NativeRigidVehicle
from models.vehicle_track.model import SpeedProfile

PROFILES = [
    dict(speed=250.0 / 3.6, x0=0.0),
    dict(speed=20.0, acceleration=0.5, speed_target=30.0, accel_start=1.5, x0=3.0),
    dict(speed=40.0, acceleration=-0.8, speed_target=10.0, accel_start=0.0, x0=-12.5),
]


@pytest.mark.parametrize("p", PROFILES)
def test_motion_is_the_vehicle_track_speed_profile_bit_for_bit(p):
    v = NativeRigidVehicle(**p)
    ref = SpeedProfile(p["x0"], p["speed"], p.get("acceleration", 0.0),
                       p.get("speed_target", p["speed"]), p.get("accel_start", 0.0))
    for tau in np.concatenate([np.linspace(0.0, 60.0, 6001), [1.5, 14.0, 39.0, 51.5]]):
        X, vel = v.motion(tau)
        X_ref, v_ref, _ = ref.at(float(tau))
        assert (X, vel) == (X_ref, v_ref), tau


def test_steps_give_the_motion_at_the_end_of_each_step():
    p = PROFILES[1]
    v = NativeRigidVehicle(**p)
    out = v.initialize(2.0, {})
    assert out["x_pantograph"] == p["x0"] and out["v_train"] == p["speed"]
    assert (out["z_base"], out["phi_base"], out["y_base"]) == (3.9, 0.0, 0.0)
    t, dt = 2.0, 1.0e-3
    for _ in range(3000):
        out = v.step(t, dt, {})
        assert (out["x_pantograph"], out["v_train"]) == v.motion((t - 2.0) + dt)
        t += dt


def test_constant_speed_and_the_ramp_distance():
    v = NativeRigidVehicle(speed=250.0 / 3.6, x0=7.0)
    for tau in (0.0, 0.25, 1.0, 5.472):
        assert v.motion(tau) == (7.0 + 250.0 / 3.6 * tau, 250.0 / 3.6)
    v0, a, vt, ta = 20.0, 0.5, 30.0, 1.5
    r = NativeRigidVehicle(speed=v0, acceleration=a, speed_target=vt, accel_start=ta, x0=0.0)
    tb = ta + (vt - v0) / a
    Xa, va = r.motion(ta)
    Xb, vb = r.motion(tb)
    assert Xa == pytest.approx(v0 * ta, rel=1e-15) and va == v0
    assert Xb - Xa == pytest.approx((vt**2 - v0**2) / (2 * a), rel=1e-13)
    assert vb == vt
    eps = 1e-9
    assert r.motion(ta - eps)[1] == pytest.approx(r.motion(ta + eps)[1], abs=1e-8)
    assert r.motion(tb - eps)[1] == pytest.approx(r.motion(tb + eps)[1], abs=1e-8)
    assert r.motion(tb + 10.0)[0] == pytest.approx(Xb + vt * 10.0, rel=1e-14)


def test_state_repeats_a_step_bit_for_bit():
    v = NativeRigidVehicle(**PROFILES[2])
    v.initialize(0.0, {})
    for i in range(10):
        v.step(i * 0.1, 0.1, {})
    s = v.get_state()
    first = v.step(1.0, 0.1, {})
    v.set_state(s)
    assert v.step(1.0, 0.1, {}) == first


@pytest.mark.parametrize("params, needles", [
    (dict(speed=-1.0), ("speed", "negative")),
    (dict(h_roof=0.0), ("h_roof", "> 0")),
    (dict(speed=30.0, acceleration=1.0, speed_target=20.0), ("acceleration", "does not lead")),
    (dict(acceleration=1.0, speed_target=-2.0), ("speed_target", "negative")),
    (dict(x0=float("nan")), ("x0", "not finite")),
    (dict(speeed=3.0), ("speeed", "unknown parameter")),
])
def test_bad_parameters_are_refused_naming_them(params, needles):
    with pytest.raises(ConfigError) as exc:
        NativeRigidVehicle(**params)
    for n in needles:
        assert n in str(exc.value)
