"""Planar multibody single-arm pantograph in Exudyn (docs/study_case.md).

Governing equations: the constrained multibody equations of the planar linkage (index 3),

    M(q) q'' + C_q^T lambda = f(q, q', t),      C(q, t) = 0,

for the six moving rigid members (lower arm, lower link, upper arm, upper link, head frame,
collector head) jointed to the frame, the seven revolute joints of docs/study_case.md, a
prismatic guide of the collector on the head frame with the suspension spring-damper along it.
The frame moves with the roof: it is the ground the linkage is jointed to, at the mount's
displacement (``frame_as_ground``; or a seventh body held by three coordinate constraints, the
same motion to round-off with 6 more unknowns). f holds gravity, the uplift drive torque on the
lower arm (tau = tau_cal + k_drive (theta_cal - theta1)), the joint-1 friction (Exudyn bristle
model: sticks below the friction torque, slides above), the contact force (-F_contact at the
strip), the electromagnetic force at the strip and the aerodynamic forces at each member's
midpoint (head frame and wings at the strip). Exudyn works in its x-y plane: Exudyn y is the
vertical z here.

Integration: Exudyn's generalized-alpha solver, stepped one communication step at a time without
re-initialisation (docs/exudyn_state.md); exact state restore by re-initialising the solver from the
saved state and algorithmic accelerations (docs/exudyn_state.md).

Verified against (tests/verification/test_pantograph_mb_*.py): the closed-form loop closure of
kinematics.py (head trajectory and pitch over the working range), the static force balance by
virtual work (static characteristic), the friction hysteresis designed into joint 1, and the
vertical dynamics at the head against the reduced 2-DOF model computed from the kinematics and
against the EN 50318 lumped model.
"""
from __future__ import annotations

import math

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (LoadForceVector, LoadMassProportional, LoadTorqueVector,
                                  MarkerBodyMass, MarkerBodyPosition, MarkerBodyRigid,
                                  MarkerNodeCoordinate, NodeGenericData, NodePointGround,
                                  NodeRigidBody2D, ObjectConnectorCoordinate,
                                  ObjectConnectorCoordinateSpringDamper,
                                  ObjectConnectorCoordinateSpringDamperExt,
                                  ObjectConnectorSpringDamper, ObjectGround,
                                  ObjectJointPrismatic2D,
                                  ObjectJointRevolute2D, ObjectRigidBody2D)

from ..common.pantograph import check_inputs
from ..common.errors import InputError, StepFailed
from ..common.params import ConfigError
from .kinematics import COMPONENTS, LoopClosureError, body_pose, head_transfer_factors, rot
from .kinematics import aero_points as kin_aero_points
from .params import PantographMBParams

#: bodies of the model, in build order
BODIES = ("frame", "lower_arm", "lower_link", "upper_arm", "upper_link", "head", "collector")
#: aerodynamic component -> body that carries it (wings act on the collector head)
AERO_BODY = {"frame": "frame", "lower_arm": "lower_arm", "lower_link": "lower_link",
             "upper_arm": "upper_arm", "upper_link": "upper_link", "head": "head",
             "wings": "collector"}
#: joints of docs/study_case.md: number -> (body 1, body 2, joint point name)
JOINTS = {1: ("frame", "lower_arm", "A"), 2: ("frame", "lower_link", "B"),
          3: ("lower_link", "upper_arm", "C"), 4: ("lower_arm", "upper_link", "D"),
          5: ("lower_arm", "upper_arm", "E"), 6: ("upper_link", "head", "G"),
          7: ("upper_arm", "head", "H")}

INPUTS = (("F_contact", 0.0), ("z_base", None), ("phi_base", 0.0), ("y_base", 0.0),
          ("F_em_x", 0.0), ("F_em_y", 0.0), ("F_em_z", 0.0), ("F_aero_z", 0.0),
          ("z_head_eq", 0.0)) + tuple((f"F_aero_{a}_{c}", 0.0) for c in COMPONENTS
                                      for a in "xyz")


def _copy_state(state: dict) -> dict:
    """An independent copy of a state (see PantographMBModel.get_state)."""
    return {"system": [np.array(v, float) for v in state["system"]],
            "a_alg": np.array(state["a_alg"], float),
            "ode2_tt": np.array(state["ode2_tt"], float),
            "ae": np.array(state["ae"], float), "t": state["t"],
            "base_offsets": list(state["base_offsets"])}


def aero_points(params: PantographMBParams) -> dict:
    """Component -> (body, local point [m] in kinematics.body_pose axes) where its
    aerodynamic force acts: see kinematics.aero_points (member midpoints, strip)."""
    return kin_aero_points(params.data.linkage)


class PantographMBModel:
    """Exudyn multibody pantograph behind the pantograph port contract (see module docstring).

    Call order: ``__init__`` (cheap, no Exudyn) -> ``initialize`` (builds and calibrates the
    Exudyn model at the initial head height; may be called again) -> ``step`` ...;
    ``get_state``/``set_state`` any time after ``initialize``.
    """

    def __init__(self, params: PantographMBParams):
        self.params = params
        self.linkage = params.data.linkage.linkage()
        lk = params.data.linkage
        self.th_range = (lk.th_min, lk.th_max)
        self.mbs = None
        self.tau_cal = 0.0
        self.t = 0.0
        self._check_geometry()

    def _check_geometry(self) -> None:
        """The loops must close over the whole joint-1 range and the strip must rise
        monotonically with theta1 through the working range (else ConfigError naming the
        data file and keys)."""
        src = self.params.source or "<parameters>"
        ths = np.linspace(*self.th_range, 141)
        try:
            z = np.array([self.linkage.strip_height(t) for t in ths])
        except LoopClosureError as exc:
            raise LoopClosureError(
                f"{src}: [linkage] the geometry (A_m, B_m, *_length_m, c_local_m, d_local_m, "
                f"g_local_m) cannot be assembled over lower_arm_angle_min_rad.."
                f"lower_arm_angle_max_rad: {exc}") from None
        if np.any(np.diff(z) <= 0):
            raise ConfigError(f"{src}: [linkage] the strip height does not rise monotonically "
                              f"with the lower-arm angle over lower_arm_angle_min_rad.."
                              f"lower_arm_angle_max_rad (a loop passes a dead point)")
        h_min, h_max = self.working_range()
        if not (z[0] <= h_min and h_max <= z[-1]):
            raise ConfigError(f"{src}: [linkage] working range [{h_min}, {h_max}] m is not "
                              f"reachable: the joint-1 range gives strip heights "
                              f"[{z[0]:.3f}, {z[-1]:.3f}] m")

    # ------------------------------------------------------------------------------- geometry --
    def working_range(self) -> tuple:
        """(min, max) working height of the strip above the mount [m]."""
        lk = self.params.data.linkage
        return lk.h_min, lk.h_max

    def angle_for_height(self, h: float) -> float:
        """Lower-arm angle [rad] for strip height h [m] above the mount (InputError outside
        the working range)."""
        h_min, h_max = self.working_range()
        if not (math.isfinite(h) and h_min <= h <= h_max):
            raise InputError(f"working height {h!r} m above the frame is outside the working "
                             f"range [{h_min}, {h_max}] m of {self.params.source}")
        return self.linkage.angle_for_height(h, self.th_range)

    def friction_torque(self) -> float:
        """Joint-1 friction torque [N m] sized by the raising-lowering force difference.

        Quasi-static: raising, friction lowers the head force by T/J; lowering raises it by T/J
        (J = dz_strip/dtheta1 at the reference height), so the hysteresis is 2 T / J.
        """
        fr = self.params.data.friction
        th = self.linkage.angle_for_height(fr.reference_height, self.th_range)
        J = self.head_lever(th)
        return 0.5 * self.params.hysteresis * J

    def head_lever(self, th1: float, dth: float = 1e-7) -> float:
        """dz_strip/dtheta1 [m/rad] at lower-arm angle th1 (kinematics)."""
        return (self.linkage.strip_height(th1 + dth) - self.linkage.strip_height(th1 - dth)) / (
            2 * dth)

    def transfer_factors(self, h: float) -> dict:
        """Virtual-work head-transfer factors at working height h [m]: component ->
        (dz_head-equivalent per N in x, per N in z) [-] (collector suspension rigid)."""
        return head_transfer_factors(self.linkage, self.angle_for_height(h),
                                     aero_points(self.params))

    # ---------------------------------------------------------------------------------- build --
    def _build(self, th1: float) -> None:
        """Build the Exudyn system in the configuration of lower-arm angle th1 (closed exactly
        by the kinematics, so no assembly step is needed)."""
        p = self.params
        bp = p.data.bodies
        s = self.linkage.solve(th1)
        self.config0 = s
        # the old solver refers to the old system's data: free it before the system
        self._release()
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        g = p.gravity
        self.SC, self.mbs = SC, mbs
        nodes, bodies, poses = {}, {}, {}
        ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
        self.frame_ground = None
        if p.frame_as_ground:
            # the frame is the ground the linkage is jointed to, moved with the roof (its
            # position = the mount's displacement); its weight and aerodynamic force go straight
            # to the roof, as through the constraints of the body formulation below
            self.frame_ground = mbs.AddObject(ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
            bodies["frame"], poses["frame"] = self.frame_ground, (np.zeros(2), 0.0)
        for name in BODIES:
            if name in bodies:
                continue
            origin, ang = body_pose(s, name)
            b = getattr(bp, name)
            com = origin + rot(ang) @ np.asarray(b.com_local, float)
            n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[com[0], com[1], ang]))
            o = mbs.AddObject(ObjectRigidBody2D(nodeNumber=n, mass=b.mass, inertia=b.inertia))
            m_mass = mbs.AddMarker(MarkerBodyMass(bodyNumber=o))
            mbs.AddLoad(LoadMassProportional(markerNumber=m_mass, loadVector=[0.0, -g, 0.0]))
            nodes[name], bodies[name], poses[name] = n, o, (com, ang)
        self.nodes, self.bodies = nodes, bodies

        def marker_at(body, P):
            com, ang = poses[body]
            loc = rot(-ang) @ (np.asarray(P, float) - com)
            return mbs.AddMarker(MarkerBodyPosition(bodyNumber=bodies[body],
                                                    localPosition=[loc[0], loc[1], 0.0]))

        # body formulation: the frame moved with the roof by three coordinate constraints
        # (offsets = displacements)
        self.base_constraints = []
        if not p.frame_as_ground:
            for k in range(3):
                mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes["frame"], coordinate=k))
                self.base_constraints.append(mbs.AddObject(ObjectConnectorCoordinate(
                    markerNumbers=[m_ground, mk], offset=0.0)))
        # the seven revolute joints of docs/study_case.md
        self.joints = {}
        for j, (b1, b2, pt) in JOINTS.items():
            self.joints[j] = mbs.AddObject(ObjectJointRevolute2D(
                markerNumbers=[marker_at(b1, s[pt]), marker_at(b2, s[pt])]))
        # collector head: prismatic guide along the head-frame vertical axis + spring-damper
        S, th3 = s["S"], s["th3"]
        com_c = poses["collector"][0]
        m_head_rigid = mbs.AddMarker(MarkerBodyRigid(
            bodyNumber=bodies["head"],
            localPosition=list(np.r_[rot(-th3) @ (s["H"] - poses["head"][0]), 0.0])))
        m_coll = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bodies["collector"],
                                               localPosition=[0.0, 0.0, 0.0]))
        self.prismatic = mbs.AddObject(ObjectJointPrismatic2D(
            markerNumbers=[m_head_rigid, m_coll], axisMarker0=[0.0, 1.0, 0.0],
            normalMarker1=[1.0, 0.0, 0.0], constrainRotation=True))
        sus = p.data.suspension
        L_eq = float(np.hypot(*(com_c - s["H"])))
        m_c = bp.collector.mass
        # preload: the springs carry F_static and the collector weight at the static position
        self.suspension = mbs.AddObject(ObjectConnectorSpringDamper(
            markerNumbers=[marker_at("head", s["H"]), m_coll], referenceLength=L_eq,
            stiffness=sus.stiffness, damping=sus.damping,
            force=-(p.F_static + m_c * g) * math.cos(th3)))
        # loads: strip (contact + EM), aero per component, drive torque
        self.load_strip = mbs.AddLoad(LoadForceVector(markerNumber=marker_at("collector", S),
                                                      loadVector=[0.0, -p.F_static, 0.0]))
        self.load_aero = {}
        for c, (body, loc) in aero_points(p).items():
            if AERO_BODY[c] == "frame" and p.frame_as_ground:
                continue                      # (to the roof: see the frame above)
            origin, ang = body_pose(s, body)
            P = origin + rot(ang) @ np.asarray(loc, float)
            self.load_aero[c] = mbs.AddLoad(LoadForceVector(
                markerNumber=marker_at(AERO_BODY[c], P), loadVector=[0.0, 0.0, 0.0]))
        self.load_drive = mbs.AddLoad(LoadTorqueVector(
            markerNumber=mbs.AddMarker(MarkerBodyRigid(bodyNumber=bodies["lower_arm"],
                                                       localPosition=[0.0, 0.0, 0.0])),
            loadVector=[0.0, 0.0, 0.0]))
        # joint-1 coordinates: relative rotation lower arm - frame
        m_rf = m_ground if p.frame_as_ground else mbs.AddMarker(
            MarkerNodeCoordinate(nodeNumber=nodes["frame"], coordinate=2))
        m_ra = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes["lower_arm"], coordinate=2))
        if p.data.drive.stiffness > 0.0:
            # spring drive: torque k (theta_cal - theta1); zero at the build (calibration) angle
            mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[m_rf, m_ra], stiffness=p.data.drive.stiffness, offset=0.0))
        fr = p.data.friction
        self.T_friction = self.friction_torque()
        n_data = mbs.AddNode(NodeGenericData(numberOfDataCoordinates=3,
                                             initialCoordinates=[0.0, 0.0, 0.0]))
        # Without friction (T = 0) Exudyn applies no friction force, but its PostNewton check
        # still compares the bristle force with the limit 0, "switches to slip" with slip force 0
        # (= the stick state again) and reports an error: every step repeats its Newton solve
        # discontinuous.maxIterations = 5 times with identical results (measured, 1.13.6). A zero
        # bristle stiffness/damping gives the same forces and no spurious error.
        T_on = self.T_friction != 0.0
        self.friction = mbs.AddObject(ObjectConnectorCoordinateSpringDamperExt(
            markerNumbers=[m_rf, m_ra], nodeNumber=n_data, stiffness=0.0, damping=0.0,
            dynamicFrictionForce=self.T_friction, staticFrictionOffsetForce=0.0,
            stickingStiffness=fr.sticking_stiffness if T_on else 0.0,
            stickingDamping=fr.sticking_damping if T_on else 0.0,
            viscousFrictionFactor=fr.viscous, frictionProportionalZone=0.0,
            # mechanical stops of joint 1 (folded / fully raised), relative to the build angle
            useLimitStops=True, limitStopsLower=self.th_range[0] - th1,
            limitStopsUpper=self.th_range[1] - th1, limitStopsStiffness=1.0e6,
            limitStopsDamping=1.0e4, activeConnector=False))
        # lock of joint 1 used by the static calibration (docs/exudyn_state.md)
        self.lock = mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m_rf, m_ra],
                                                            offset=0.0, activeConnector=True))
        self.node_strip = nodes["collector"]
        self.strip_local = np.r_[rot(-th3) @ (S - com_c), 0.0]
        self._strip_ref = (float(com_c[0]), float(com_c[1]), float(th3))
        self._strip_loc = (float(self.strip_local[0]), float(self.strip_local[1]))
        mbs.Assemble()
        self._strip_i = mbs.GetNodeODE2Index(nodes["collector"])
        self._base_z = None if p.frame_as_ground else self.base_constraints[1]
        self._frame_position = [0.0, 0.0, 0.0]     # (reused: the frame ground's position)
        self._dt_solver_1 = p.dt_solver * (1.0 + 1e-9)   # dt up to this: one solver step
        self._F_static = float(p.F_static)
        # the step's hot path: loads in a fixed order (strip first), the last values written
        # (NaN: not yet written), Exudyn methods bound once
        self._aero_keys = tuple((ld, f"F_aero_x_{c}", f"F_aero_z_{c}", 2 + 2 * j)
                                for j, (c, ld) in enumerate(self.load_aero.items()))
        self._last_loads = [math.nan] * (2 + 2 * len(self._aero_keys))
        # one reused [fx, fz, 0] list per load (strip first, then the aero loads)
        self._load_vectors = [[0.0, 0.0, 0.0] for _ in range(1 + len(self._aero_keys))]
        self._set_load = mbs.SetLoadParameter
        self._set_object = mbs.SetObjectParameter
        self._bind_state_views()
        # two snapshot buffers, written in turn (see _snapshot); none holds the rollback state
        # when the other is written
        self._snap_pool = [self._new_snapshot(), self._new_snapshot()]
        self._snap_next = 0
        self._snap = None        # state at the start of the next step (see step)

    def _release(self) -> None:
        """Free the Exudyn objects, solver first (it refers to the system's data; freeing the
        system first can corrupt the heap at interpreter exit)."""
        for name in ("_snap", "_snap_pool", "_init_state", "_get_a_alg", "_solve_steps", "_it",
                     "_q", "_v", "_a", "_ae", "_data", "solver", "_set_load", "_set_object",
                     "mbs", "SC"):
            if getattr(self, name, None) is not None:
                setattr(self, name, None)

    def __del__(self):
        try:
            self._release()
        except Exception:
            pass

    # ------------------------------------------------------------------------------ settings --
    def _settings(self, t0: float) -> exu.SimulationSettings:
        p = self.params
        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ss.solution.sensors.writePeriod = 1e10
        ss.show.computationTime = False
        ss.show.statistics = False
        ss.timeIntegration.verboseMode = 0
        ss.staticSolver.verboseMode = 0
        ss.linearSolver.solverType = exu.LinearSolverType.EigenDense
        ss.timeIntegration.startTime = t0
        ss.timeIntegration.endTime = t0 + p.dt_solver
        ss.timeIntegration.numberOfSteps = 1
        # Newton stops when the residual (L2 over the equations: forces [N], torques [N m],
        # constraints [m]) is below newton_abs_tolerance (1e-3 N: 1e-5 of F_static) or
        # newton_tolerance times the initial residual (~1.5e3 N here: the predictor starts with
        # zero accelerations and multipliers). One iteration usually leaves ~1e-4 N.
        ss.timeIntegration.newton.relativeTolerance = p.newton_tolerance
        ss.timeIntegration.newton.absoluteTolerance = p.newton_abs_tolerance
        # modified Newton: SolveSteps computes a fresh Jacobian at the first iteration of every
        # call (one call = one solver step here) and Exudyn refreshes it when the friction
        # connector's PostNewton signals a stick/slip switch or the contraction is poor; the
        # later iterations of a step reuse it (full Newton: one Jacobian per iteration)
        ss.timeIntegration.newton.useModifiedNewton = p.modified_newton
        ss.timeIntegration.generalizedAlpha.spectralRadius = p.spectral_radius
        ss.timeIntegration.generalizedAlpha.computeInitialAccelerations = True
        # NOTE: adaptiveStep = False makes every SolveSteps call cost grow with the number of
        # calls (measured, exudyn 1.13.6); the default (True) only reduces h after a failure
        ss.staticSolver.newton.relativeTolerance = 1e-12
        ss.staticSolver.newton.absoluteTolerance = 1e-10
        ss.staticSolver.numberOfLoadSteps = 1
        ss.staticSolver.adaptiveStep = False
        return ss

    def _static(self) -> None:
        if not self.mbs.SolveStatic(self._static_settings, updateInitialValues=True):
            raise StepFailed("static solution of the pantograph did not converge")

    def _lock_reaction(self) -> float:
        return float(self.mbs.GetObjectOutput(self.lock, exu.OutputVariableType.Force))

    # ----------------------------------------------------------------------------- protocol --
    def _check(self, inputs: dict, t: float) -> None:
        check_inputs(inputs, t)

    def initialize(self, t0: float, inputs: dict) -> dict:
        """Build the model with the head at ``z_head_eq`` (else the default working height),
        calibrate the drive so the static contact force is F_static there, start the solver."""
        self._check(inputs, t0)
        p = self.params
        self.z_base0 = float(inputs.get("z_base", p.z_base_default))
        phi = float(inputs.get("phi_base", 0.0))
        z_eq = float(inputs.get("z_head_eq", 0.0))
        h = (z_eq - self.z_base0) / math.cos(phi) if z_eq > 0.0 else p.working_height_default
        try:
            th1 = self.angle_for_height(h)
        except InputError as exc:
            raise InputError(f"initialization at t = {t0:.6g} s: z_head_eq = {z_eq!r} m, "
                             f"z_base = {self.z_base0!r} m: {exc}") from None
        key = (float(t0), self.z_base0, phi, h)
        if self.mbs is not None and key == getattr(self, "_init_key", None):
            # the master's initialization loop asks again with the same operating point:
            # reuse the calibrated model instead of rebuilding and calibrating it again
            self.set_state(self._init_state)
            self._forget_loads()
            self._set_loads({**inputs, "F_contact": p.F_static})
            return self._outputs(inputs)
        self.th1_cal = th1
        self._build(th1)
        self._static_settings = self._settings(t0)
        self.tau_cal = self._calibrate(p.F_static)
        # dynamics: unlock joint 1, switch friction on, start the solver from the static state
        mbs = self.mbs
        mbs.SetObjectParameter(self.lock, "activeConnector", False)
        mbs.SetObjectParameter(self.friction, "activeConnector", True)
        self.t = float(t0)
        self.settings = self._settings(t0)
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.solver.InitializeSolver(mbs, self.settings)
        self.solver.timer.useTimer = False      # no per-phase timers in the step
        self._it = self.solver.it               # a reference (pybind), cached for the step
        self._solve_steps = self.solver.SolveSteps
        self._get_a_alg = self.solver.GetAAlgorithmic
        self.base_offsets = [0.0, 0.0, 0.0]
        self._bind_state_views()
        self._init_key, self._init_state = key, _copy_state(self._snapshot())
        self._snap = _copy_state(self._init_state)
        # static equilibrium with F_contact = F_static (models/README.md), whatever F_contact
        # says; aerodynamic and EM inputs act from the first step on (a start transient)
        self._set_loads({**inputs, "F_contact": p.F_static})
        return self._outputs(inputs)

    def _calibrate(self, F: float) -> float:
        """Drive torque [N m] for static contact force F at the build angle (lock joint 1,
        the lock's reaction is linear in the drive torque: two static solves)."""
        mbs = self.mbs
        mbs.SetLoadParameter(self.load_strip, "loadVector", [0.0, -F, 0.0])
        r = []
        for tau in (0.0, 100.0):
            mbs.SetLoadParameter(self.load_drive, "loadVector", [0.0, 0.0, tau])
            self._static()
            r.append(self._lock_reaction())
        tau = -r[0] * 100.0 / (r[1] - r[0])
        mbs.SetLoadParameter(self.load_drive, "loadVector", [0.0, 0.0, tau])
        self._static()
        self.lock_residual = self._lock_reaction()
        return tau

    def _forget_loads(self) -> None:
        """The next _set_loads writes every load (after loads were set directly)."""
        self._last_loads[:] = [math.nan] * len(self._last_loads)

    def _set_loads(self, inputs: dict) -> None:
        """Write the held loads into Exudyn, only those that changed (compared exactly; each
        SetLoadParameter is a call into Exudyn): strip (contact + EM), then the aero loads."""
        get = inputs.get
        last = self._last_loads
        set_load = self._set_load
        vecs = self._load_vectors
        fx, fz = get("F_em_x", 0.0), get("F_em_z", 0.0) - get("F_contact", 0.0)
        if fx != last[0] or fz != last[1]:
            vec = vecs[0]
            vec[0] = last[0] = fx
            vec[1] = last[1] = fz
            set_load(self.load_strip, "loadVector", vec)
        for ld, kx, kz, k in self._aero_keys:
            fx, fz = get(kx, 0.0), get(kz, 0.0)
            if fx != last[k] or fz != last[k + 1]:
                vec = vecs[k >> 1]
                vec[0] = last[k] = fx
                vec[1] = last[k + 1] = fz
                set_load(ld, "loadVector", vec)

    def _set_base(self, dz: float) -> None:
        """Frame (mount) displacement dz [m] upwards: the frame ground's position, or the
        offset of the vertical frame constraint."""
        if dz != self.base_offsets[1]:
            if self._base_z is None:
                pos = self._frame_position
                pos[1] = dz
                self._set_object(self.frame_ground, "referencePosition", pos)
            else:
                self._set_object(self._base_z, "offset", dz)
            self.base_offsets[1] = dz

    def step(self, t: float, dt: float, inputs: dict) -> dict:
        """Advance from t to t + dt (forces held); outputs at t + dt.

        The solver takes steps of ``dt_solver`` (the last one clipped). When the base moves
        and dt spans several solver steps, the frame offset is ramped linearly over them
        (a position input: the frame gets the step's mean velocity instead of a jump).
        StepFailed (Newton failure even after Exudyn's step reduction) restores the state of t.

        Hot path (docs/exudyn_state.md "Cost of one communication step": ~0.25 of the step
        around SolveSteps in the study's case, mostly the Exudyn setter calls): the state of
        t + dt is read once after the solve (views on Exudyn's state vectors copied into a
        reused buffer, plus the algorithmic accelerations); it gives the outputs and is kept as
        the rollback snapshot of the next step (nothing changes the Exudyn state between two
        steps: get_state/set_state/initialize replace the snapshot, static_force_at drops it; a
        step whose t is not the model's time takes a fresh one).
        """
        check_inputs(inputs, t)
        get = inputs.get
        snap = self._snap
        if snap is None or abs(t - self.t) > 1e-9 * dt:
            snap = self._snapshot()
        self._set_loads(inputs)
        z_base = get("z_base", self.z_base0)
        dz1 = z_base - self.z_base0
        dz0 = self.base_offsets[1]
        t1 = t + dt
        try:
            if dt <= self._dt_solver_1:
                self._set_base(dz1)
                self._solve_to(t1, t)
            else:
                n_sub = math.ceil(dt / self.params.dt_solver - 1e-9)
                if dz1 == dz0:
                    self._solve_to(t1, t)
                else:
                    for k in range(1, n_sub + 1):
                        self._set_base(dz0 + (dz1 - dz0) * k / n_sub)
                        self._solve_to(t + dt * k / n_sub, t)
        except StepFailed:
            self.set_state(snap)
            raise
        self.t = t1
        self._snap = snap = self._snapshot()     # outputs and the next step's rollback state
        return self._head_outputs(snap["system"][0], snap["system"][1], z_base, get)

    def _solve_to(self, t_end: float, t: float) -> None:
        self._it.endTime = t_end
        if not self._solve_steps(self.mbs, self.settings):
            raise StepFailed(f"Exudyn Newton iteration failed in the step at t = {t:.6g} s")

    def static_force_at(self, h: float, F_trial: float | None = None) -> float:
        """Static contact force [N] the calibrated drive holds at working height h [m]
        (Exudyn: lock joint 1 at the angle of h, solve statically for two trial forces; the
        lock reaction is linear in the force). Leaves the model in static-analysis mode: use
        a separate instance from the one being time-stepped."""
        th = self.angle_for_height(h)
        mbs = self.mbs
        self._forget_loads()
        self._snap = None
        mbs.SetObjectParameter(self.friction, "activeConnector", False)
        mbs.SetObjectParameter(self.lock, "activeConnector", True)
        mbs.SetObjectParameter(self.lock, "offset", th - self.th1_cal)
        F0 = self.params.F_static if F_trial is None else F_trial
        r = []
        for F in (F0, F0 + 10.0):
            mbs.SetLoadParameter(self.load_strip, "loadVector", [0.0, -F, 0.0])
            self._static()
            r.append(self._lock_reaction())
        return F0 - r[0] * 10.0 / (r[1] - r[0])

    # ------------------------------------------------------------------------------- state --
    def _bind_state_views(self) -> None:
        """numpy views on Exudyn's current state vectors (GetSystemStateDict with reference):
        read without a copy. Taken again after every (re)initialisation of the solver (the
        vectors keep their memory over steps, saves and restores: measured, exudyn 1.13.6)."""
        d = self.mbs.systemData.GetSystemStateDict(exu.ConfigurationType.Current, reference=True)
        self._q, self._v, self._a = d["ODE2Coords"], d["ODE2Coords_t"], d["ODE2Coords_tt"]
        self._ae, self._data = d["AECoords"], d["dataCoords"]

    def _new_snapshot(self) -> dict:
        """An empty snapshot of this model's sizes (see _snapshot)."""
        system = [np.empty_like(self._q), np.empty_like(self._v), np.empty(0),
                  np.empty_like(self._ae), np.empty_like(self._data)]
        return {"system": system, "a_alg": None, "ode2_tt": np.empty_like(self._a),
                "ae": system[3], "t": 0.0, "base_offsets": [0.0, 0.0, 0.0]}

    def _snapshot(self) -> dict:
        """Everything the solver carries between steps, copied into the next of the two
        snapshot buffers (valid until the snapshot after the next; ``get_state`` copies it):
        system state [ODE2, ODE2_t, ODE1, AE, data], generalized-alpha algorithmic
        accelerations (a new array from Exudyn), current accelerations, time, base offsets."""
        snap = self._snap_pool[self._snap_next]
        self._snap_next ^= 1
        q, v, _, ae, data = snap["system"]
        q[:] = self._q                            # (slice assignment: half of np.copyto's
        v[:] = self._v                            # cost on these short vectors)
        ae[:] = self._ae
        data[:] = self._data
        snap["ode2_tt"][:] = self._a
        snap["a_alg"] = self._get_a_alg()
        snap["t"] = self.t
        snap["base_offsets"][:] = self.base_offsets
        return snap

    def get_state(self) -> dict:
        """Complete, independent state: Exudyn system state + generalized-alpha algorithmic
        accelerations + current accelerations + AE, time and base offsets (docs/exudyn_state.md).

        Saving also re-initialises the solver from the saved data (as ``set_state`` does), so
        the run continuing after ``get_state`` and every run restored from it do the same
        arithmetic: a restored model repeats the following steps bit for bit. (Without that, a
        restored run differs by ~1e-14 m/s in velocity from the continuing one; the saved run
        differs from a never-saved one by the same round-off.)
        """
        state = _copy_state(self._snapshot())
        self.set_state(state)        # (it keeps its own copy: ``state`` is the caller's alone)
        return state

    def set_state(self, state: dict) -> None:
        """Restore ``get_state`` exactly: the saved state becomes the initial configuration,
        the saved algorithmic accelerations the initial accelerations, and the solver is
        re-initialised from them without recomputing accelerations (docs/exudyn_state.md)."""
        mbs, sd, ss = self.mbs, self.mbs.systemData, self.settings
        offsets = [float(off) for off in state["base_offsets"]]
        if self.frame_ground is not None:
            if offsets[2] != 0.0:
                raise ValueError("set_state: a rotated frame belongs to a different model")
            self._frame_position[:] = [offsets[0], offsets[1], 0.0]
            mbs.SetObjectParameter(self.frame_ground, "referencePosition", self._frame_position)
        else:
            for k, off in enumerate(offsets):
                mbs.SetObjectParameter(self.base_constraints[k], "offset", off)
        self.base_offsets = offsets
        if len(state["system"][0]) != len(sd.GetODE2Coordinates()):
            raise ValueError("set_state: the state belongs to a different model")
        sd.SetSystemState([list(v) for v in state["system"]], exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates_tt(list(state["a_alg"]), exu.ConfigurationType.Initial)
        ga = ss.timeIntegration.generalizedAlpha
        ga.computeInitialAccelerations = False
        ga.resetAccelerations = False
        ss.timeIntegration.startTime = state["t"]
        ss.timeIntegration.endTime = state["t"] + self.params.dt_solver
        self.solver.InitializeSolverInitialConditions(mbs, ss)
        sd.SetODE2Coordinates_tt(list(state["ode2_tt"]), exu.ConfigurationType.Current)
        sd.SetAECoordinates(list(state["ae"]), exu.ConfigurationType.Current)
        ga.computeInitialAccelerations = True
        ga.resetAccelerations = True
        self.t = state["t"]
        self._bind_state_views()
        # rollback snapshot of the next step: an own copy of exactly what was restored
        self._snap = _copy_state(state)

    def strip_state(self) -> tuple:
        """(x, z, v_x, v_z) of the strip in the Exudyn plane [m], [m/s] (mount at rest = 0):
        collector node coordinates (reference + displacement) and the rigid offset to the strip
        (r = R(phi) s_local, v = v_node + omega x r)."""
        return self._strip(self._q, self._v)

    def _strip(self, q, v) -> tuple:
        """strip_state from the ODE2 coordinates q and velocities v (arrays)."""
        i = self._strip_i
        x0, z0, a0 = self._strip_ref
        sx, sz = self._strip_loc
        a = a0 + q.item(i + 2)
        c, s_ = math.cos(a), math.sin(a)
        rx, rz = c * sx - s_ * sz, s_ * sx + c * sz
        w = v.item(i + 2)
        return (x0 + q.item(i) + rx, z0 + q.item(i + 1) + rz, v.item(i) - w * rz,
                v.item(i + 1) + w * rx)

    def head_pitch(self) -> float:
        """Head frame pitch [rad] (0: level)."""
        return float(self.mbs.GetNodeOutput(self.nodes["head"],
                                            exu.OutputVariableType.Rotation)[-1])

    def lower_arm_angle(self) -> float:
        """theta1 [rad]."""
        return float(self.mbs.GetNodeOutput(self.nodes["lower_arm"],
                                            exu.OutputVariableType.Rotation)[-1])

    def _outputs(self, inputs: dict) -> dict:
        get = inputs.get
        return self._head_outputs(self._q, self._v, get("z_base", self.z_base0), get)

    def _head_outputs(self, q, v, z_base, get) -> dict:
        """Output ports from the ODE2 coordinates q and velocities v (arrays), the mount height
        z_base and inputs.get (strip_state, then the roll rotation about the mount)."""
        _, z, _, vz = self._strip(q, v)
        h = z - self.base_offsets[1]              # strip above the mount in the pantograph plane
        phi = get("phi_base", 0.0)
        return {"z_head": float(z_base + h * math.cos(phi)), "v_head": vz,
                "y_head": float(get("y_base", 0.0) - h * math.sin(phi)),
                "F_static": self._F_static}
