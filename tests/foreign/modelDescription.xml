<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="LowPass" guid="{5e1c7a3e-9d0b-4f5e-8f59-0a1c2b3d4e5f}"
    description="First-order low-pass filter with a feedthrough gain, written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="lowpass" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="input voltage">
      <Real start="0" unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="exact" description="filtered voltage">
      <Real start="0" unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="T" valueReference="2" causality="parameter" variability="tunable" description="time constant">
      <Real start="0.05" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="tunable" description="gain of y_gain">
      <Real start="2" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="y_gain" valueReference="4" causality="output" variability="continuous" initial="calculated" description="k times the input">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="enable" valueReference="5" causality="input" variability="discrete" description="1: filter, 0: hold">
      <Integer start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="5" dependencies="1" dependenciesKind="dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1 4" dependenciesKind="dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
