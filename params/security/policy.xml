<?xml version="1.0" encoding="UTF-8"?>
<!-- The access-control policy of the OIL graph that `oil launch` runs secured, in SROS2's policy
     format (what `ros2 security generate_artifacts` reads; `oil security generate-artifacts` reads it).
     One enclave per node, /oil/<node>, allowed only the topics that node uses; everything else is
     denied. /cmd: the control node and, during an OIL run, the supervisor that relays the chosen
     driver. /odom and the camera: the simulator alone. A teacher may publish only /teacher_K/cmd.
     The bag player is left out: give it an enclave of your own to replay into a secured graph. -->
<policy version="0.2.0">
  <enclaves>
    <!-- The simulator: the only publisher of the vehicle's state, its camera and the clock; it obeys /cmd. -->
    <enclave path="/oil/simulator">
      <profiles>
        <profile ns="/" node="simulator">
          <topics publish="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/clock</topic>
            <topic>/camera/image_raw</topic>
            <topic>/camera/camera_info</topic>
            <topic>/track</topic>
            <topic>/sim/step</topic>
            <topic>/sim/control_result</topic>
            <topic>/sim/events</topic>
            <topic>/tf</topic>
            <topic>/tf_static</topic>
            <topic>/track/markers</topic>
            <topic>/waypoints/markers</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/cmd</topic>
            <topic>/sim/control</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>/sim/reset</service>
            <service>/sim/pause</service>
            <service>/sim/step_frames</service>
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Teacher 1: reads observations, publishes only its own command topic. -->
    <enclave path="/oil/teacher_1">
      <profiles>
        <profile ns="/" node="teacher_1">
          <topics publish="ALLOW">
            <topic>/teacher_1/cmd</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/track</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Teacher 2: reads observations, publishes only its own command topic. -->
    <enclave path="/oil/teacher_2">
      <profiles>
        <profile ns="/" node="teacher_2">
          <topics publish="ALLOW">
            <topic>/teacher_2/cmd</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/track</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Teacher 3: reads observations, publishes only its own command topic. -->
    <enclave path="/oil/teacher_3">
      <profiles>
        <profile ns="/" node="teacher_3">
          <topics publish="ALLOW">
            <topic>/teacher_3/cmd</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/track</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Teacher 4: reads observations, publishes only its own command topic. -->
    <enclave path="/oil/teacher_4">
      <profiles>
        <profile ns="/" node="teacher_4">
          <topics publish="ALLOW">
            <topic>/teacher_4/cmd</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/track</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Teacher 5: reads observations, publishes only its own command topic. -->
    <enclave path="/oil/teacher_5">
      <profiles>
        <profile ns="/" node="teacher_5">
          <topics publish="ALLOW">
            <topic>/teacher_5/cmd</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/track</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- The control node: the learned controller, the one node that drives /cmd (remapped from /control/cmd). -->
    <enclave path="/oil/control">
      <profiles>
        <profile ns="/" node="control">
          <topics publish="ALLOW">
            <topic>/control/cmd</topic>
            <topic>/cmd</topic>
            <topic>/control/model_status</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/perception/waypoints</topic>
            <topic>/control_model</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Perception: camera in, predicted waypoints out. -->
    <enclave path="/oil/perception">
      <profiles>
        <profile ns="/" node="perception">
          <topics publish="ALLOW">
            <topic>/perception/waypoints</topic>
            <topic>/perception/waypoints/markers</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/camera/image_raw</topic>
            <topic>/camera/camera_info</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- The OIL supervisor: publishes the chosen driver's command on /cmd during an OIL run, the models and the simulator's requests. -->
    <enclave path="/oil/supervisor">
      <profiles>
        <profile ns="/" node="supervisor">
          <topics publish="ALLOW">
            <topic>/cmd</topic>
            <topic>/control_model</topic>
            <topic>/sim/control</topic>
            <topic>/oil/status</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/oil/rollout/requests</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/teacher_1/cmd</topic>
            <topic>/teacher_2/cmd</topic>
            <topic>/teacher_3/cmd</topic>
            <topic>/teacher_4/cmd</topic>
            <topic>/teacher_5/cmd</topic>
            <topic>/control/cmd</topic>
            <topic>/sim/control_result</topic>
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/sim/step</topic>
            <topic>/control/model_status</topic>
            <topic>/parameter_events</topic>
            <topic>/oil/rollout/results</topic>
            <topic>/oil/rollout/workers</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- An OIL rollout worker: takes the rollouts addressed to it and the learner's networks, answers with the results. -->
    <enclave path="/oil/rollout_worker">
      <profiles>
        <profile ns="/" node="rollout_worker">
          <topics publish="ALLOW">
            <topic>/oil/rollout/results</topic>
            <topic>/oil/rollout/workers</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/oil/rollout/requests</topic>
            <topic>/control_model</topic>
            <topic>/parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- The bag recorder: reads every topic of the graph, publishes none. -->
    <enclave path="/oil/recorder">
      <profiles>
        <profile ns="/" node="recorder">
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/track</topic>
            <topic>/odom</topic>
            <topic>/waypoints</topic>
            <topic>/camera/image_raw</topic>
            <topic>/camera/camera_info</topic>
            <topic>/cmd</topic>
            <topic>/control/cmd</topic>
            <topic>/control_model</topic>
            <topic>/oil/status</topic>
            <topic>/sim/step</topic>
            <topic>/sim/control</topic>
            <topic>/sim/control_result</topic>
            <topic>/control/model_status</topic>
            <topic>/perception/waypoints</topic>
            <topic>/tf</topic>
            <topic>/tf_static</topic>
            <topic>/track/markers</topic>
            <topic>/waypoints/markers</topic>
            <topic>/perception/waypoints/markers</topic>
            <topic>/diagnostics</topic>
            <topic>/sim/events</topic>
            <topic>/oil/rollout/requests</topic>
            <topic>/oil/rollout/results</topic>
            <topic>/oil/rollout/workers</topic>
            <topic>/teacher_1/cmd</topic>
            <topic>/teacher_2/cmd</topic>
            <topic>/teacher_3/cmd</topic>
            <topic>/teacher_4/cmd</topic>
            <topic>/teacher_5/cmd</topic>
            <topic>/parameter_events</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
