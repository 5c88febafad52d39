<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Torque" guid="{94ba9071-383c-46ef-a641-61e25c0969fd}"
    description="Motor constant with units declared by definition, fixed communication step, written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="torque" canHandleVariableCommunicationStepSize="false"
      canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="N*m/A"><BaseUnit kg="1" m="2" s="-2" A="-1"/></Unit>
    <Unit name="N*m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="deg"><BaseUnit rad="1" factor="0.017453292519943295"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="calls refused with fmi2Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="current" valueReference="0" causality="input" variability="continuous" description="motor current">
      <Real start="0" unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="k_t" valueReference="1" causality="parameter" variability="tunable" description="motor (torque) constant">
      <Real start="0.5" unit="N*m/A" min="0" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="tau" valueReference="2" causality="output" variability="continuous" initial="calculated" description="torque k_t * current">
      <Real unit="N*m"/>
    </ScalarVariable>
    <ScalarVariable name="angle" valueReference="3" causality="output" variability="continuous" initial="exact" description="integral of tau read as a rate in deg/s">
      <Real start="0" unit="deg"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
