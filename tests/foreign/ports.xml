<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Ports" guid="{1a5ef6a4-6fbd-440a-bc16-b7b2c0abd553}"
    description="Direct-feedthrough ports of every FMI 2.0 type, one instance per process, written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="ports" canHandleVariableCommunicationStepSize="true"
      canBeInstantiatedOnlyOncePerProcess="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode" description="operating mode">
      <Enumeration>
        <Item name="off" value="1" description="standing still"/>
        <Item name="slow" value="2" description="half speed"/>
        <Item name="fast" value="3" description="full speed"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="calls refused with fmi2Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="n_in" valueReference="0" causality="input" variability="discrete" description="count">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="n_out" valueReference="1" causality="output" variability="discrete" initial="exact" description="twice n_in">
      <Integer start="2"/>
    </ScalarVariable>
    <ScalarVariable name="on_in" valueReference="2" causality="input" variability="discrete" description="switch">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="on_out" valueReference="3" causality="output" variability="discrete" initial="exact" description="not on_in">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="mode_in" valueReference="4" causality="input" variability="discrete" description="operating mode">
      <Enumeration declaredType="Mode" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="mode_out" valueReference="5" causality="output" variability="discrete" initial="exact" description="mode_in passed through">
      <Enumeration declaredType="Mode" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="label_in" valueReference="6" causality="input" variability="discrete" description="a label">
      <String start="a"/>
    </ScalarVariable>
    <ScalarVariable name="label_out" valueReference="7" causality="output" variability="discrete" initial="exact" description="label_in followed by an exclamation mark">
      <String start="a!"/>
    </ScalarVariable>
    <ScalarVariable name="speed" valueReference="8" causality="output" variability="discrete" initial="exact" description="scale * mode_in * n_in when on_in, else 0">
      <Real start="2" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="scale" valueReference="9" causality="parameter" variability="fixed" description="factor of speed">
      <Real start="1" unit="1" min="0" max="10"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="4" dependencies="3"/>
      <Unknown index="6" dependencies="5"/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="9" dependencies="1 3 5"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
