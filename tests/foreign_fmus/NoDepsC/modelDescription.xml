<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="NoDepsC"
  guid="{71c9e0a4-d35b-4e86-9f12-a6b83c0d5e27}"
  description="y = k u + b with direct feedthrough, its output dependencies not declared (unknown); a plain C FMU for the uams-cosim tests"
  author="uams-cosim tests"
  version="1.0"
  generationTool="hand-written C (tests/foreign_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="NoDepsC"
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

  <UnitDefinitions>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="refused calls (always logged)"/>
    <Category name="logStatusDiscard" description="status kinds that are not available"/>
    <Category name="logCalls" description="trace of the life-cycle calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"
                    description="input">
      <Real unit="V" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
                    initial="calculated" description="k u + b, at once (direct feedthrough)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"
                    initial="exact" description="gain">
      <Real start="0.5"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="b" valueReference="3" causality="parameter" variability="fixed"
                    initial="exact" description="offset">
      <Real unit="V" start="1"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- no dependencies attribute: the dependencies are unknown, importers must assume
         that y depends on every input (and, at initialisation, on every parameter) -->
    <Outputs>
      <Unknown index="2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
