<?xml version="1.0" encoding="UTF-8"?>
<!-- A bouncing ball: impacts are events inside fmi2DoStep. Units with display units. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="BouncingBall"
  guid="{c0a1e2d3-0004-4d1c-9a11-a11765e50004}"
  description="A ball under gravity bouncing with restitution e"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="BouncingBall"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="cm" factor="100"/>
      <DisplayUnit name="mm" factor="1000"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Height"><Real quantity="Length" unit="m" displayUnit="cm" min="0"/></SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Bounces"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="exact" description="Height of the ball"><Real declaredType="Height" start="1"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="exact" description="Velocity, up is positive"><Real unit="m/s" displayUnit="km/h" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="g" valueReference="2" causality="parameter" variability="fixed" description="Gravity"><Real unit="m/s2" start="9.81"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="e" valueReference="3" causality="parameter" variability="tunable" description="Coefficient of restitution"><Real start="0.7" min="0" max="1"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="v_min" valueReference="4" causality="parameter" variability="fixed" description="Slower rebounds come to rest (> 0)"><Real unit="m/s" start="0.1"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="bounces" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="resting" valueReference="0" causality="output" variability="discrete"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
