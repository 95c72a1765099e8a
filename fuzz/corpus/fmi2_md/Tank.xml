<?xml version="1.0" encoding="UTF-8"?>
<!-- Test fixture: FMI names as OpenModelica, 20-sim or MapleSim export them (`der(h)`, `pipe.T[2]`, names with spaces and quotes), locals and derivatives, and inputs of every base type. -->
<fmiModelDescription fmiVersion="2.0" modelName="Tank" guid="{00000000-0000-0000-0000-000000000003}" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Tank" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
    </Unit>
    <Unit name="K/s">
      <BaseUnit K="1" s="-1"/>
    </Unit>
    <Unit name="m3/s">
      <BaseUnit m="3" s="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="fill" value="1"/>
        <Item name="drain" value="2"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="h" valueReference="1" causality="local" variability="continuous" initial="exact">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="2"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="pipe.T[2]" valueReference="3" causality="local" variability="continuous" initial="exact">
      <Real unit="K" start="300"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="der(pipe.T[2])" valueReference="4" causality="local" variability="continuous" initial="calculated">
      <Real unit="K/s" derivative="4"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="q_in" valueReference="5" causality="input" variability="continuous">
      <Real unit="m3/s" start="0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="flow in" valueReference="6" causality="input" variability="continuous">
      <Real unit="m3/s" start="0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="valve.open" valueReference="7" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="n[1]" valueReference="8" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="mode" valueReference="9" causality="input" variability="discrete">
      <Enumeration declaredType="Mode" start="1"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="tag" valueReference="10" causality="input" variability="discrete">
      <String start=""/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="y" valueReference="11" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="a.b[1]" valueReference="12" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="A" valueReference="13" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="p 1" valueReference="14" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="say &quot;hi&quot;\now" valueReference="15" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="A2" valueReference="16" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="der(y)" valueReference="17" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="out(1)" valueReference="18" causality="output" variability="continuous" initial="calculated">
      <Real unit="m3/s"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="in(1)" valueReference="19" causality="input" variability="continuous">
      <Real unit="m3/s" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
