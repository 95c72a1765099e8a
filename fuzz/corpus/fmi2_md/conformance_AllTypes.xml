<?xml version="1.0" encoding="UTF-8"?>
<!-- Every FMI 2.0 base type in and out, with direct feedthrough. No DefaultExperiment. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="AllTypes"
  guid="{c0a1e2d3-0001-4d1c-9a11-a11765e50001}"
  description="Each output equals its input of the same type at once (direct feedthrough)"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="AllTypes"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <TypeDefinitions>
    <SimpleType name="Level">
      <Enumeration>
        <Item name="low" value="1"/>
        <Item name="medium" value="2"/>
        <Item name="high" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="real_continuous_in" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="real_discrete_in" valueReference="1" causality="input" variability="discrete"><Real start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="real_continuous_out" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="real_discrete_out" valueReference="3" causality="output" variability="discrete"><Real/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="int_in" valueReference="0" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="int_out" valueReference="1" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="enum_in" valueReference="2" causality="input" variability="discrete"><Enumeration declaredType="Level" start="1"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="enum_out" valueReference="3" causality="output" variability="discrete"><Enumeration declaredType="Level"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="bool_in" valueReference="0" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="bool_out" valueReference="1" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="string_in" valueReference="0" causality="input" variability="discrete"><String start="initial text"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="string_out" valueReference="1" causality="output" variability="discrete"><String/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="6" dependencies="5"/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="10" dependencies="9"/>
      <Unknown index="12" dependencies="11"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="6" dependencies="5"/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="10" dependencies="9"/>
      <Unknown index="12" dependencies="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
