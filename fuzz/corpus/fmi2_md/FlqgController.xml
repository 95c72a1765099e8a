<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FlqgController" guid="{e5b2f45b-2dcb-1c97-cb55-6571752dda32}" description="Discrete-time LQR / fuzzy LQR with Kalman filter and high-gain observer for the double inverted pendulum on a cart, sampled at Ts. Timing: set the inputs to the measurements at t+h, then doStep(t, h) computes u for t+h (hold it until the next point); ExitInitializationMode designs the controller. The estimator starts from the first measurement it receives: with y_* set during initialization u(t0) acts on it, otherwise u(t0) = 0 and the first doStep starts the estimator. h must be an integer multiple of Ts." author="dipc project" version="0.1.0" generationTool="fmi2-export 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="FlqgController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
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
  <TypeDefinitions>
    <SimpleType name="ControlLaw" description="State-feedback law">
      <Enumeration>
        <Item name="LQR" value="1" description="linear quadratic regulator"/>
        <Item name="FLQR" value="2" description="fuzzy LQR (Section 3.1)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Estimator" description="Where the state used by the law comes from">
      <Enumeration>
        <Item name="none" value="1" description="measurements used directly"/>
        <Item name="kalman" value="2" description="steady-state Kalman filter on all six measurements"/>
        <Item name="hgo" value="3" description="high-gain observer on the three positions"/>
        <Item name="hgo_kalman" value="4" description="HGO outputs filtered by the Kalman filter (Fig. 5)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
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
    <ScalarVariable name="y_theta0" valueReference="0" description="Measured cart position" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_theta1" valueReference="1" description="Measured angle of the first pendulum" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_theta2" valueReference="2" description="Measured angle of the second pendulum" causality="input" variability="continuous">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_dtheta0" valueReference="3" description="Measured cart velocity; ignored by the estimators hgo and hgo_kalman" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_dtheta1" valueReference="4" description="Measured angular velocity of the first pendulum; ignored by hgo and hgo_kalman" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_dtheta2" valueReference="5" description="Measured angular velocity of the second pendulum; ignored by hgo and hgo_kalman" causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="ref_theta0" valueReference="6" description="Cart position set point: the law acts on xhat − [ref_theta0, 0, 0, 0, 0, 0]" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="7" description="Force command for time t+h, to hold until the next communication point (after force_limit)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_theta0" valueReference="8" description="Estimated cart position used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_theta1" valueReference="9" description="Estimated angle of the first pendulum used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_theta2" valueReference="10" description="Estimated angle of the second pendulum used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_dtheta0" valueReference="11" description="Estimated cart velocity used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_dtheta1" valueReference="12" description="Estimated angular velocity of the first pendulum used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="xhat_dtheta2" valueReference="13" description="Estimated angular velocity of the second pendulum used by the law" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="fuzzy_e" valueReference="14" description="Fused error e = (K1 e0 + K2 e1 + K3 e2)/K3 of Eq. (14), on the set-point error (input of the FLC before K_E; computed for both laws, used by FLQR)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="fuzzy_ec" valueReference="15" description="Fused error change ec = (K4 e3 + K5 e4 + K6 e5)/K6 of Eq. (14) (before K_EC; used by FLQR)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="Ts" valueReference="16" description="Sample period; every communication step must be a positive integer multiple of it" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.000001" max="10" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="Q1" valueReference="17" description="LQR state weight on theta0 (diagonal of Q)" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="Q2" valueReference="18" description="LQR state weight on theta1" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="Q3" valueReference="19" description="LQR state weight on theta2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="Q4" valueReference="20" description="LQR state weight on dtheta0" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="Q5" valueReference="21" description="LQR state weight on dtheta1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="Q6" valueReference="22" description="LQR state weight on dtheta2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="R" valueReference="23" description="LQR input weight (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="K1" valueReference="24" description="Explicit gain on theta0 (used when use_explicit_gain); default: the paper's printed K" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.16"/>
    </ScalarVariable>
    <ScalarVariable name="K2" valueReference="25" description="Explicit gain on theta1" causality="parameter" variability="fixed" initial="exact">
      <Real start="-125.95"/>
    </ScalarVariable>
    <ScalarVariable name="K3" valueReference="26" description="Explicit gain on theta2" causality="parameter" variability="fixed" initial="exact">
      <Real start="145.03"/>
    </ScalarVariable>
    <ScalarVariable name="K4" valueReference="27" description="Explicit gain on dtheta0" causality="parameter" variability="fixed" initial="exact">
      <Real start="4.84"/>
    </ScalarVariable>
    <ScalarVariable name="K5" valueReference="28" description="Explicit gain on dtheta1" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1.08"/>
    </ScalarVariable>
    <ScalarVariable name="K6" valueReference="29" description="Explicit gain on dtheta2" causality="parameter" variability="fixed" initial="exact">
      <Real start="12.63"/>
    </ScalarVariable>
    <ScalarVariable name="K_E" valueReference="30" description="FLC input scaling of e (paper: 3; default 0.2 recovers from pi/6)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="K_EC" valueReference="31" description="FLC input scaling of ec (paper: 0.3); ignored when fuzzy_auto_scale" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="K_U" valueReference="32" description="FLC output scaling (paper: 32); ignored when fuzzy_auto_scale. u = -K_U * FLC(K_E e, K_EC ec)" causality="parameter" variability="fixed" initial="exact">
      <Real start="32"/>
    </ScalarVariable>
    <ScalarVariable name="fuzzy_universe" valueReference="33" description="Half-width U of the FLC universe [-U, U] (inputs clamped to it; output sets on it)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="fuzzy_width" valueReference="34" description="Half-width of the seven triangular sets in units of their spacing U/3 (&gt; 0.5; 1 = neighbours cross at 0.5)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="alpha1" valueReference="35" description="HGO gain alpha1 (Section 3.3)" causality="parameter" variability="fixed" initial="exact">
      <Real start="9"/>
    </ScalarVariable>
    <ScalarVariable name="alpha2" valueReference="36" description="HGO gain alpha2 (Section 3.3)" causality="parameter" variability="fixed" initial="exact">
      <Real start="6"/>
    </ScalarVariable>
    <ScalarVariable name="eps" valueReference="37" description="HGO epsilon; poles of s^2 + (alpha2/eps) s + alpha1/eps^2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_force" valueReference="38" description="Kalman: PSD of white process noise entering with the force (N^2 s)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state1" valueReference="39" description="Kalman: PSD of process noise added to d(theta0)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state2" valueReference="40" description="Kalman: PSD of process noise added to d(theta1)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state3" valueReference="41" description="Kalman: PSD of process noise added to d(theta2)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state4" valueReference="42" description="Kalman: PSD of process noise added to d(dtheta0)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state5" valueReference="43" description="Kalman: PSD of process noise added to d(dtheta1)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="kf_q_state6" valueReference="44" description="Kalman: PSD of process noise added to d(dtheta2)/dt" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r1" valueReference="45" description="Kalman: variance of the theta0 measurement (the HGO's with hgo_kalman)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.000001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r2" valueReference="46" description="Kalman: variance of the theta1 measurement" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.000001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r3" valueReference="47" description="Kalman: variance of the theta2 measurement" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.000001"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r4" valueReference="48" description="Kalman: variance of the dtheta0 measurement (HGO estimate with hgo_kalman)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r5" valueReference="49" description="Kalman: variance of the dtheta1 measurement" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="kf_r6" valueReference="50" description="Kalman: variance of the dtheta2 measurement" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="design_m0" valueReference="51" description="Design model: cart mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="design_m1" valueReference="52" description="Design model: first pendulum mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="design_m2" valueReference="53" description="Design model: second pendulum mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="design_L1" valueReference="54" description="Design model: first pendulum length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="design_L2" valueReference="55" description="Design model: second pendulum length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="design_J1" valueReference="56" description="Design model: first pendulum inertia" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.015"/>
    </ScalarVariable>
    <ScalarVariable name="design_J2" valueReference="57" description="Design model: second pendulum inertia" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.009"/>
    </ScalarVariable>
    <ScalarVariable name="design_g" valueReference="58" description="Design model: gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.8"/>
    </ScalarVariable>
    <ScalarVariable name="force_limit" valueReference="59" description="|u| is limited to this value when &gt; 0 (0 = no limit)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="K_used1" valueReference="60" description="Gain in use on theta0 (u = -K x for LQR)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_used2" valueReference="61" description="Gain in use on theta1" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_used3" valueReference="62" description="Gain in use on theta2" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_used4" valueReference="63" description="Gain in use on dtheta0" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_used5" valueReference="64" description="Gain in use on dtheta1" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_used6" valueReference="65" description="Gain in use on dtheta2" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_E_used" valueReference="66" description="FLC input scaling of e in use" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_EC_used" valueReference="67" description="FLC input scaling of ec in use (derived when fuzzy_auto_scale)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="K_U_used" valueReference="68" description="FLC output scaling in use (derived when fuzzy_auto_scale)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="law" valueReference="0" description="Control law: LQR (u = -K (xhat - xref)) or FLQR (u = -K_U FLC(K_E e, K_EC ec))" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ControlLaw" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="estimator" valueReference="1" description="State estimator: none (measurements used directly), kalman (all six measured), hgo (positions only), hgo_kalman (HGO then Kalman, Fig. 5)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Estimator" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="law_code" valueReference="2" description="Integer form of law for importers without Enumerations (OSP libcosim): 1 = LQR, 2 = FLQR; when set, it decides the law (setting law and law_code to different codes is an error)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="estimator_code" valueReference="3" description="Integer form of estimator: 1 = none, 2 = kalman, 3 = hgo, 4 = hgo_kalman; when set, it decides the estimator (setting estimator and estimator_code to different codes is an error)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="4" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="use_explicit_gain" valueReference="0" description="Use K1..K6 instead of the LQR design from Q1..Q6, R" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="fuzzy_auto_scale" valueReference="1" description="Derive K_EC = K_E K6/K3 and K_U = K3/(g0 K_E), g0 the FLC slope at 0 along an axis, so the FLQR has the LQR's slope along each input axis at the origin (min-max inference is not additive off the axes); false uses K_EC and K_U as set" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
