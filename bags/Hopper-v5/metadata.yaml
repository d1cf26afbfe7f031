rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    deterministic: 'false'
    env_id: Hopper-v5
    feature4irl_version: 0.1.0
    policy: bags/experts/Hopper-v5/policy.zip
    policy_sha256: 
      bd09083795e312ab256d0187e00f9f627ddce0ec0fcfb8bc21638a6338294844
    recorded_by: feature4irl_ros expert node
    reproducible: 'true'
    seed: '0'
    state_names: '["rootz.position", "rooty.position", "thigh_joint.position", "leg_joint.position",
      "foot_joint.position", "rootx.velocity", "rootz.velocity", "rooty.velocity",
      "thigh_joint.velocity", "leg_joint.velocity", "foot_joint.velocity"]'
  duration:
    nanoseconds: 355272000000
  files:
  - duration:
      nanoseconds: 355272000000
    message_count: 133230
    path: Hopper-v5.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 133230
  relative_file_paths:
  - Hopper-v5.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 44410
    topic_metadata:
      name: /sim/state
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/EnvState
      type_description_hash: 
        RIHS01_294928ab09d47c8b34f70f2b7b8b442dd63c61f78efe60f1915e5cfa01aa37e9
  - message_count: 44358
    topic_metadata:
      name: /sim/action
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/Action
      type_description_hash: 
        RIHS01_25e698b28d944fe0346c603a4c00ac2c3d4f19bc07e089acbd26553dd811eb94
  - message_count: 52
    topic_metadata:
      name: /demo/episode
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/EpisodeSummary
      type_description_hash: 
        RIHS01_e1ef7b26aa746c663814d6648d40fecaeef204837abde9f0cabe712fa9335de5
  - message_count: 44410
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  version: 9
