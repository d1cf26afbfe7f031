rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    deterministic: 'false'
    env_id: Acrobot-v1
    feature4irl_version: 0.1.0
    policy: bags/experts/Acrobot-v1/policy.zip
    policy_sha256: 
      490c368907a03a3fa87dde1cfb0d6a27f530b495f088919550da84361ef1a869
    recorded_by: feature4irl_ros expert node
    reproducible: 'true'
    seed: '0'
    state_names: '["cos_theta1", "sin_theta1", "cos_theta2", "sin_theta2", "theta1_dot",
      "theta2_dot"]'
  duration:
    nanoseconds: 1579400000000
  files:
  - duration:
      nanoseconds: 1579400000000
    message_count: 15796
    path: Acrobot-v1.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 15796
  relative_file_paths:
  - Acrobot-v1.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 7898
    topic_metadata:
      name: /sim/state
      offered_qos_profiles: []
      serialization_format: cdr
      type: feature4irl_msgs/msg/EnvState
      type_description_hash: 
        RIHS01_294928ab09d47c8b34f70f2b7b8b442dd63c61f78efe60f1915e5cfa01aa37e9
  - message_count: 7798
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
  version: 9
