<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="TypesC"
  guid="{3f8e2b71-9c4d-4a05-b6e2-7d1a0c5f9e48}"
  description="One variable of every FMI 2.0 type with direct feedthrough; a plain C FMU for the uams-cosim tests"
  author="uams-cosim tests"
  version="1.0"
  generationTool="hand-written C (tests/foreign_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="TypesC"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <LogCategories>
    <Category name="logStatusError" description="refused calls (always logged)"/>
    <Category name="logStatusDiscard" description="status kinds that are not available"/>
    <Category name="logCalls" description="trace of the life-cycle calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u_real" valueReference="0" causality="input" variability="continuous"
                    description="Real input">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="u_int" valueReference="1" causality="input" variability="discrete"
                    description="Integer input">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="u_bool" valueReference="2" causality="input" variability="discrete"
                    description="Boolean input">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y_real" valueReference="3" causality="output" variability="continuous"
                    initial="calculated" description="gain * u_real + u_int">
      <Real/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y_int" valueReference="4" causality="output" variability="discrete"
                    initial="calculated" description="u_int + offset_int">
      <Integer/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y_bool" valueReference="5" causality="output" variability="discrete"
                    initial="calculated" description="not u_bool if invert, else u_bool">
      <Boolean/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="count" valueReference="6" causality="output" variability="discrete"
                    initial="exact" description="number of fmi2DoStep calls made">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="positive" valueReference="7" causality="output" variability="discrete"
                    initial="calculated" description="y_real &gt; 0">
      <Boolean/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="gain" valueReference="8" causality="parameter" variability="fixed"
                    initial="exact" description="gain of u_real in y_real">
      <Real start="1"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="offset_int" valueReference="9" causality="parameter" variability="fixed"
                    initial="exact" description="added to u_int in y_int">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="invert" valueReference="10" causality="parameter" variability="fixed"
                    initial="exact" description="y_bool = not u_bool if true, u_bool if false">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="label" valueReference="11" causality="parameter" variability="fixed"
                    initial="exact" description="a text, readable with fmi2GetString">
      <String start="none"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1 2"/>
      <Unknown index="5" dependencies="2"/>
      <Unknown index="6" dependencies="3"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies="1 2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 9"/>
      <Unknown index="5" dependencies="2 10"/>
      <Unknown index="6" dependencies="3 11"/>
      <Unknown index="8" dependencies="1 2 9"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
