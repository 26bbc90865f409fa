<?xml version="1.0" encoding="UTF-8"?>
<!-- SubjugatorCPD: the PD controller of pd_controller.c.  Its inputs and outputs are the
     controller role's interface (ControllerPorts, fmus/controller/controller_fmu.py): the same names,
     causalities, units and value references as SubjugatorSMC.  tests/c_fmu.py builds it. -->
<fmiModelDescription fmiVersion="2.0" modelName="SubjugatorCPD" guid="{6f0c3a52-2d1e-4c6b-9a51-3c0de5a1b7c4}"
  description="PD controller for Subjugator written in C against the FMI 2.0 headers: per-DOF PD on the body-frame error, motor forces by B^-1 (eq 14), saturated at 107 N."
  generationTool="hand-written (tests/c/pd_controller_fmu)" variableNamingConvention="structured"
  author="Subjugator FMI toolkit contributors" license="MIT" version="1.0.0">
  <CoSimulation modelIdentifier="SubjugatorCPD" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="pd_controller.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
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
      <BaseUnit rad="1" s="-1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit rad="1" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Log messages with fmi2Error status."/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="300.0" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="x_d" valueReference="0" description="desired north position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y_d" valueReference="1" description="desired east position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="z_d" valueReference="2" description="desired depth (NED z, down)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="roll_d" valueReference="3" description="desired roll angle phi" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="pitch_d" valueReference="4" description="desired pitch angle theta" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="yaw_d" valueReference="5" description="desired yaw angle psi (heading)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="x_d_dot" valueReference="6" description="time derivative of the desired north position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y_d_dot" valueReference="7" description="time derivative of the desired east position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="z_d_dot" valueReference="8" description="time derivative of the desired depth (NED z, down)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="roll_d_dot" valueReference="9" description="time derivative of the desired roll angle phi" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="pitch_d_dot" valueReference="10" description="time derivative of the desired pitch angle theta" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="yaw_d_dot" valueReference="11" description="time derivative of the desired yaw angle psi (heading)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="x_d_ddot" valueReference="12" description="second time derivative of the desired north position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="y_d_ddot" valueReference="13" description="second time derivative of the desired east position (NED)" causality="input" variability="continuous">
      <Real start="0" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="z_d_ddot" valueReference="14" description="second time derivative of the desired depth (NED z, down)" causality="input" variability="continuous">
      <Real start="0" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="roll_d_ddot" valueReference="15" description="second time derivative of the desired roll angle phi" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="pitch_d_ddot" valueReference="16" description="second time derivative of the desired pitch angle theta" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="yaw_d_ddot" valueReference="17" description="second time derivative of the desired yaw angle psi (heading)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="u" valueReference="18" description="fed-back surge velocity (body x) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="v" valueReference="19" description="fed-back sway velocity (body y) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="w" valueReference="20" description="fed-back heave velocity (body z, down) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="p" valueReference="21" description="fed-back roll rate (body x) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="q" valueReference="22" description="fed-back pitch rate (body y) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="r" valueReference="23" description="fed-back yaw rate (body z) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="x" valueReference="24" description="fed-back north position (NED) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="y" valueReference="25" description="fed-back east position (NED) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="z" valueReference="26" description="fed-back depth (NED z, down) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="roll" valueReference="27" description="fed-back roll angle phi (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="pitch" valueReference="28" description="fed-back pitch angle theta (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="yaw" valueReference="29" description="fed-back yaw angle psi (heading) (estimated or true)" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="f_xL" valueReference="30" description="force commanded to the left surge motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="f_xR" valueReference="31" description="force commanded to the right surge motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="f_yT" valueReference="32" description="force commanded to the top sway motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="f_yB" valueReference="33" description="force commanded to the bottom sway motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="f_zF" valueReference="34" description="force commanded to the front heave motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="f_zB" valueReference="35" description="force commanded to the back heave motor (eq 15), saturated" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="s_u" valueReference="36" description="PD error combination e_dot + (kp/kd) e in u (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="s_v" valueReference="37" description="PD error combination e_dot + (kp/kd) e in v (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="s_w" valueReference="38" description="PD error combination e_dot + (kp/kd) e in w (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="s_p" valueReference="39" description="PD error combination e_dot + (kp/kd) e in p (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="s_q" valueReference="40" description="PD error combination e_dot + (kp/kd) e in q (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="s_r" valueReference="41" description="PD error combination e_dot + (kp/kd) e in r (body frame); the force is -kd times it" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <!-- The outputs are computed in fmi2DoStep from the inputs at the start of the step:
         no direct feed-through. -->
    <Outputs>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <!-- fmi2ExitInitializationMode computes them from the inputs. -->
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
