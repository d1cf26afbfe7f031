rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    deterministic: 'false'
    env_id: Reacher-v5
    feature4irl_version: 0.1.0
    policy: bags/experts/Reacher-v5/policy.zip
    policy_sha256: 
      42d06e7a86233469be8852fc9d6e27c640ed30fb749f3fb3d4ce4c07549731cf
    recorded_by: feature4irl_ros expert node
    reproducible: 'true'
    seed: '0'
    state_names: '["joint0.cos", "joint1.cos", "joint0.sin", "joint1.sin", "target_x.position",
      "target_y.position", "joint0.velocity", "joint1.velocity", "fingertip_minus_target.x",
      "fingertip_minus_target.y"]'
  duration:
    nanoseconds: 101980000000
  files:
  - duration:
      nanoseconds: 101980000000
    message_count: 15300
    path: Reacher-v5.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 15300
  relative_file_paths:
  - Reacher-v5.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 5100
    topic_metadata:
      name: /sim/state
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/EnvState
      type_description_hash: 
        RIHS01_294928ab09d47c8b34f70f2b7b8b442dd63c61f78efe60f1915e5cfa01aa37e9
  - message_count: 5000
    topic_metadata:
      name: /sim/action
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/Action
      type_description_hash: 
        RIHS01_25e698b28d944fe0346c603a4c00ac2c3d4f19bc07e089acbd26553dd811eb94
  - message_count: 100
    topic_metadata:
      name: /demo/episode
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/EpisodeSummary
      type_description_hash: 
        RIHS01_e1ef7b26aa746c663814d6648d40fecaeef204837abde9f0cabe712fa9335de5
  - message_count: 5100
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  version: 9
