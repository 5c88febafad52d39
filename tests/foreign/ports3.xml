<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Ports3" instantiationToken="{f808d56a-ab37-4046-8089-2e9ed41fa48c}"
    description="Direct feedthrough from Float64 and Int32 inputs to Float64 and Boolean outputs, written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="ports3" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUState="false" canSerializeFMUState="false" hasEventMode="false"
      providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="calls refused with fmi3Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="a" valueReference="1" causality="input" variability="continuous" start="0" unit="m" description="length"/>
    <Int32 name="n" valueReference="2" causality="input" variability="discrete" start="2" description="count"/>
    <Float64 name="y" valueReference="3" causality="output" variability="continuous" initial="calculated" unit="m" description="a times n"/>
    <Boolean name="big" valueReference="4" causality="output" variability="discrete" initial="calculated" description="|y| is greater than 1 m"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="1 2"/>
    <Output valueReference="4" dependencies="1 2"/>
    <InitialUnknown valueReference="3" dependencies="1 2"/>
    <InitialUnknown valueReference="4" dependencies="1 2"/>
  </ModelStructure>
</fmiModelDescription>
