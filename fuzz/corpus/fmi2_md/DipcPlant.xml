<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DipcPlant" guid="{8b04c968-82ba-1452-1506-51ba18a29a50}" description="Nonlinear double inverted pendulum on a cart, Eq. (9) of 'Fuzzy LQG with high-gain observer for robust control of a double inverted pendulum on a cart' with the corrected C matrix; fixed-step RK4 inside each communication step (see substeps, max_step)" author="dipc project" version="0.1.0" generationTool="fmi2-export 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="DipcPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Messages of calls that return fmi2Warning (on by default)"/>
    <Category name="logStatusDiscard" description="Messages of calls that return fmi2Discard (on by default)"/>
    <Category name="logStatusError" description="Messages of calls that return fmi2Error (on by default)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi2Fatal (on by default)"/>
    <Category name="logCalls" description="Every FMI call on this instance with its arguments; Get/Set calls with variable names and values (off by default)"/>
    <Category name="logAll" description="Everything, in every category (off by default)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="120" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" description="Control force on the cart" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_dist" valueReference="1" description="External disturbance force on the cart, added to u" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="shift_theta0" valueReference="2" description="Accumulated external displacement of the cart: when it changes between two steps, the cart position jumps by the change at the start of the next step (the value at initialization is the baseline)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="theta0" valueReference="3" description="Cart position" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="theta1" valueReference="4" description="Angle of the first (lower) pendulum from the upright vertical" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="theta2" valueReference="5" description="Angle of the second (upper) pendulum from the upright vertical (absolute, not relative to the first)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta0" valueReference="6" description="Cart velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta1" valueReference="7" description="Angular velocity of the first pendulum" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta2" valueReference="8" description="Angular velocity of the second pendulum" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="energy" valueReference="9" description="Total mechanical energy T + V, potential zero at the pivot height (conserved when u = F_dist = 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="m0" valueReference="10" description="Cart mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="m1" valueReference="11" description="Mass of the first pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="m2" valueReference="12" description="Mass of the second pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="L1" valueReference="13" description="Length of the first pendulum (centre of mass at L1/2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="L2" valueReference="14" description="Length of the second pendulum (centre of mass at L2/2); 0.2 m as in Section 2 of the paper" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="J1" valueReference="15" description="Moment of inertia of the first pendulum about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.015"/>
    </ScalarVariable>
    <ScalarVariable name="J2" valueReference="16" description="Moment of inertia of the second pendulum about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.009"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="17" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.8"/>
    </ScalarVariable>
    <ScalarVariable name="theta0_start" valueReference="18" description="Initial cart position" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_start" valueReference="19" description="Initial angle of the first pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="theta2_start" valueReference="20" description="Initial angle of the second pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta0_start" valueReference="21" description="Initial cart velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta1_start" valueReference="22" description="Initial angular velocity of the first pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dtheta2_start" valueReference="23" description="Initial angular velocity of the second pendulum" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="max_step" valueReference="24" description="Longest internal RK4 step: a communication step h is split into n = max(substeps, ceil(h / max_step)) equal RK4 steps, force held constant" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.0000001" max="1" start="0.0005"/>
    </ScalarVariable>
    <ScalarVariable name="substeps" valueReference="0" description="Minimum number of classical RK4 steps per communication step (n = max(substeps, ceil(h / max_step)))" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="100000" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="19"/>
      <Unknown index="5" dependencies="20"/>
      <Unknown index="6" dependencies="21"/>
      <Unknown index="7" dependencies="22"/>
      <Unknown index="8" dependencies="23"/>
      <Unknown index="9" dependencies="24"/>
      <Unknown index="10" dependencies="11 12 13 14 15 16 17 18 19 20 21 22 23 24"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
