<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="SingleTrackDriver"
  guid="{70c49fe2-ed34-408d-b6b6-f508a488608c}"
  description="Path-following driver for the SingleTrack car: Stanley steering with curvature feedforward, a speed profile with PI pedal and brake, gear shifting; on the ISO 3888-1 double lane change or a closed track"
  author="The SingleTrack developers"
  version="0.1.0"
  copyright="Copyright 2026 The SingleTrack developers"
  license="MIT OR Apache-2.0"
  generationTool="SingleTrack xtask"
  variableNamingConvention="flat">

  <CoSimulation
    modelIdentifier="SingleTrackDriver"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="1/m"><BaseUnit m="-1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="s/m"><BaseUnit m="-1" s="1"/></Unit>
    <Unit name="s2/m"><BaseUnit m="-1" s="2"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s"/></SimpleType>
    <SimpleType name="Dimensionless"><Real unit="1"/></SimpleType>
    <SimpleType name="Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="Length"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Time"><Real quantity="Time" unit="s"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Lifecycle of the instance: instantiation, initialisation, reset, termination, gear shifts"/>
    <Category name="logStatusWarning" description="Calls that returned the status Warning (fmi2Warning, fmi3Warning), such as an input clamped to its range"/>
    <Category name="logStatusError" description="Calls that returned the status Error (fmi2Error, fmi3Error), with what was wrong and what would be right"/>
    <Category name="logAll" description="Every message, including the controller's values at each communication step"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="9" stepSize="0.01"/>

  <ModelVariables>
    <!-- The car, read before each step: index 1 to 5 -->
    <ScalarVariable name="x" valueReference="1" causality="input" variability="continuous" description="The car's x: position of its centre of gravity in the inertial frame">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="input" variability="continuous" description="The car's y: position of its centre of gravity in the inertial frame, to the left of x">
      <Real declaredType="Length" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="3" causality="input" variability="continuous" description="The car's heading (yaw angle), counter-clockwise, not wrapped">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="4" causality="input" variability="continuous" description="The car's speed">
      <Real declaredType="Velocity" start="0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="w_mot" valueReference="5" causality="input" variability="continuous" description="The car's engine speed, which decides the gear shifts">
      <Real declaredType="AngularVelocity" start="0" min="0"/>
    </ScalarVariable>

    <!-- The driver's commands and what it sees of the course, after each step: index 6 to 13 -->
    <ScalarVariable name="delta" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Steering angle of the front wheel, positive to the left: Stanley with curvature feedforward, rate-limited">
      <Real declaredType="Angle" min="-0.5" max="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="11" causality="output" variability="continuous" initial="calculated" description="Accelerator pedal position: the positive part of the speed PI's command">
      <Real declaredType="Dimensionless" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="F_B" valueReference="12" causality="output" variability="continuous" initial="calculated" description="Brake force: F_B_max times the negative part of the speed PI's command">
      <Real declaredType="Force" min="0" max="15000"/>
    </ScalarVariable>
    <ScalarVariable name="gear" valueReference="13" causality="output" variability="discrete" initial="calculated" description="Selected gear: gear_start until the first shift">
      <Integer min="1" max="5"/>
    </ScalarVariable>
    <ScalarVariable name="s" valueReference="14" causality="output" variability="continuous" initial="calculated" description="Arc length of the front axle's projection onto the course, unwrapped over the laps of the closed track">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="e_lat" valueReference="15" causality="output" variability="continuous" initial="calculated" description="The front axle's signed distance from the centre line, positive to the left of the course">
      <Real declaredType="Length"/>
    </ScalarVariable>
    <ScalarVariable name="e_psi" valueReference="16" causality="output" variability="continuous" initial="calculated" description="Heading error: the course's heading at the front axle's projection minus the car's, wrapped into (-pi, pi]">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="v_target" valueReference="17" causality="output" variability="continuous" initial="calculated" description="Target speed at s: v_ref on the lane change, the speed profile on the closed track">
      <Real declaredType="Velocity"/>
    </ScalarVariable>

    <!-- Parameters: index 14 to 43 -->
    <ScalarVariable name="course" valueReference="100" causality="parameter" variability="fixed" description="The course: 1 = ISO 3888-1 double lane change, 2 = closed track">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="v_ref" valueReference="101" causality="parameter" variability="fixed" description="Target speed: the lane change's, and the closed track's top speed">
      <Real declaredType="Velocity" start="22.2222" min="0" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="a_y_max" valueReference="102" causality="parameter" variability="fixed" description="Lateral acceleration of the closed track's speed profile: v = sqrt(a_y_max/|kappa|) in a curve">
      <Real declaredType="Acceleration" start="4.5" min="0.1" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="a_brake" valueReference="103" causality="parameter" variability="fixed" description="Deceleration of the speed profile before a curve">
      <Real declaredType="Acceleration" start="4" min="0.1" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="k_stanley" valueReference="104" causality="parameter" variability="fixed" description="Stanley gain on the front axle's distance from the centre line">
      <Real unit="1/s" start="3" min="0" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="k_soft" valueReference="105" causality="parameter" variability="fixed" description="Softening speed of the Stanley term, which keeps it finite at standstill">
      <Real declaredType="Velocity" start="1" min="0.01" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="t_preview" valueReference="106" causality="parameter" variability="fixed" description="Preview time of the curvature feedforward: the curvature is read t_preview*v ahead of the front axle">
      <Real declaredType="Time" start="0.15" min="0" max="5"/>
    </ScalarVariable>
    <ScalarVariable name="steering_rate" valueReference="107" causality="parameter" variability="fixed" description="Largest steering rate">
      <Real declaredType="AngularVelocity" start="0.5" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="delta_max" valueReference="108" causality="parameter" variability="fixed" description="Largest steering angle, at most the car's 0.5 rad">
      <Real declaredType="Angle" start="0.5" min="0" max="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="kp" valueReference="109" causality="parameter" variability="fixed" description="Proportional gain of the speed PI: command per speed error">
      <Real unit="s/m" start="0.3" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="ki" valueReference="110" causality="parameter" variability="fixed" description="Integral gain of the speed PI: command per integrated speed error">
      <Real unit="1/m" start="0.05" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="F_B_max" valueReference="111" causality="parameter" variability="fixed" description="Brake force at the command -1, at most the car's 15000 N">
      <Real declaredType="Force" start="8000" min="0" max="15000"/>
    </ScalarVariable>
    <ScalarVariable name="w_up" valueReference="112" causality="parameter" variability="fixed" description="Engine speed above which to shift up">
      <Real declaredType="AngularVelocity" start="450" min="0" max="2000"/>
    </ScalarVariable>
    <ScalarVariable name="w_down" valueReference="113" causality="parameter" variability="fixed" description="Engine speed below which to shift down">
      <Real declaredType="AngularVelocity" start="200" min="0" max="2000"/>
    </ScalarVariable>
    <ScalarVariable name="t_shift" valueReference="114" causality="parameter" variability="fixed" description="Least time between two shifts">
      <Real declaredType="Time" start="1" min="0" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="gear_start" valueReference="115" causality="parameter" variability="fixed" description="Gear before the first shift">
      <Integer start="4" min="1" max="5"/>
    </ScalarVariable>
    <ScalarVariable name="l_f" valueReference="116" causality="parameter" variability="fixed" description="The car's distance from the centre of gravity to the front axle, where the driver measures the distance from the course">
      <Real declaredType="Length" start="1.19016" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="wheelbase" valueReference="117" causality="parameter" variability="fixed" description="The car's wheelbase l_f + l_r, of the feedforward's steady-state steering angle">
      <Real declaredType="Length" start="2.565" min="0.1" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="K_us" valueReference="118" causality="parameter" variability="fixed" description="The car's understeer gradient (rad per m/s2), of the feedforward's steady-state steering angle">
      <Real unit="s2/m" start="1.38765e-3" min="-0.1" max="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="w_car" valueReference="119" causality="parameter" variability="fixed" description="Car width the lane change's cone lanes are laid out for">
      <Real declaredType="Length" start="1.75" min="0.5" max="5"/>
    </ScalarVariable>
    <ScalarVariable name="lane_offset" valueReference="120" causality="parameter" variability="fixed" description="Lateral offset of the lane change's section 3 right cone row, to the left of section 1's">
      <Real declaredType="Length" start="3.5" min="-20" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="into" valueReference="121" causality="parameter" variability="fixed" description="How far into the lanes the lane change's transitions reach">
      <Real declaredType="Length" start="5" min="0" max="12.5"/>
    </ScalarVariable>
    <ScalarVariable name="x_start" valueReference="122" causality="parameter" variability="fixed" description="Where the lane change's centre line begins">
      <Real declaredType="Length" start="-50" min="-1000" max="0"/>
    </ScalarVariable>
    <ScalarVariable name="x_end" valueReference="123" causality="parameter" variability="fixed" description="Where the lane change's centre line ends">
      <Real declaredType="Length" start="200" min="125" max="1000"/>
    </ScalarVariable>
    <ScalarVariable name="R_1" valueReference="124" causality="parameter" variability="fixed" description="Radius of the closed track's first quarter circle">
      <Real declaredType="Length" start="30" min="5" max="500"/>
    </ScalarVariable>
    <ScalarVariable name="R_2" valueReference="125" causality="parameter" variability="fixed" description="Radius of the closed track's second quarter circle">
      <Real declaredType="Length" start="60" min="5" max="500"/>
    </ScalarVariable>
    <ScalarVariable name="R_3" valueReference="126" causality="parameter" variability="fixed" description="Radius of the closed track's third quarter circle">
      <Real declaredType="Length" start="100" min="5" max="500"/>
    </ScalarVariable>
    <ScalarVariable name="R_4" valueReference="127" causality="parameter" variability="fixed" description="Radius of the closed track's fourth quarter circle">
      <Real declaredType="Length" start="40" min="5" max="500"/>
    </ScalarVariable>
    <ScalarVariable name="L_1" valueReference="128" causality="parameter" variability="fixed" description="Length of the closed track's first straight; the third and fourth close the track">
      <Real declaredType="Length" start="200" min="0" max="1000"/>
    </ScalarVariable>
    <ScalarVariable name="L_2" valueReference="129" causality="parameter" variability="fixed" description="Length of the closed track's second straight">
      <Real declaredType="Length" start="80" min="0" max="1000"/>
    </ScalarVariable>
  </ModelVariables>

  <!-- A sampled controller: DoStep computes the outputs from the inputs read at
       its start, so no output depends directly on an input (docs/driver.md,
       "Timing"). Before the first step, s, e_lat, e_psi and v_target are those
       of the car's position at ExitInitializationMode. -->
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies="29"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
