<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="jacobian2" guid="{b2d4e6f8-1a3c-4e5f-8a9b-0c1d2e3f4a06}"
    description="Test FMU: one half of the split two-mass oscillator (trapezoidal sub-steps) with its exact step Jacobian"
    generationTool="hand-written (pcosim tests/thirdparty_fmus)" variableNamingConvention="flat"
    numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="jacobian2" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"
      canNotUseMemoryManagementFunctions="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <VendorAnnotations>
    <Tool name="org.pcosim"><InterfaceJacobian semantics="step"/></Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="F_ext" valueReference="0" causality="input" variability="continuous" description="External force on the mass">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="x_in" valueReference="1" causality="input" variability="continuous" description="Position of the point the coupling spring pulls towards">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="v_in" valueReference="2" causality="input" variability="continuous" description="Velocity of that point (coupling damper)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="x" valueReference="3" causality="output" variability="continuous" initial="calculated" description="Position of the mass">
      <Real unit="m"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="v" valueReference="4" causality="output" variability="continuous" initial="calculated" description="Velocity of the mass">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="F_c" valueReference="5" causality="output" variability="continuous" initial="calculated" description="Coupling force on the body at x_in: kc (x - x_in) + cc (v - v_in)">
      <Real unit="N"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="m" valueReference="6" causality="parameter" variability="fixed" description="Mass">
      <Real unit="kg" start="1" min="0"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="k" valueReference="7" causality="parameter" variability="fixed" description="Spring to ground">
      <Real unit="N/m" start="100"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="c" valueReference="8" causality="parameter" variability="fixed" description="Damper to ground">
      <Real unit="N.s/m" start="0"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="kc" valueReference="9" causality="parameter" variability="fixed" description="Coupling spring to x_in">
      <Real unit="N/m" start="0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="cc" valueReference="10" causality="parameter" variability="fixed" description="Coupling damper to v_in">
      <Real unit="N.s/m" start="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="x0" valueReference="11" causality="parameter" variability="fixed" description="Initial position">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="v0" valueReference="12" causality="parameter" variability="fixed" description="Initial velocity">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="n_sub" valueReference="0" causality="parameter" variability="fixed" description="Trapezoidal sub-steps per communication step">
      <Integer start="4" min="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies="2 3" dependenciesKind="constant constant"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
