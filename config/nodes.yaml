# Example parameters for the four nodes (use with `--ros-args --params-file config/nodes.yaml`).
# Values here are the defaults; every one can also be given with `-p name:=value`.
simulator:
  ros__parameters:
    env_id: CartPole-v1
    seed: 0
    max_episodes: 0
    stamp_clock: ros          # simulated: stamps from the env's time step (reproducible bags)
    real_time_rate: 0.0
    wait_for_subscribers: 0   # 2: hold the first state until the expert and one monitor subscribe
    executor: events          # or single (SingleThreadedExecutor): docs/graph.md compares them
expert:
  ros__parameters:
    policy: bags/experts/CartPole-v1/policy.zip
    n_episodes: 10
    bag_path: runs/demo_bag
    deterministic: false      # the default is true; sampled actions give more varied demonstrations
    reproducible: false       # true (with stamp_clock: simulated): same seeds, same bag bytes
    executor: events
selector:
  ros__parameters:
    bags: [bags/CartPole-v1]
    k: 0                      # 0: chosen by k_rule
    k_rule: elbow             # or cv (cross-validated R², one-SE rule)
    aggregate: ""             # "": the task table's (sum on Hopper-v5), else mean; or mean / sum
    degree: 2
    include_constant: false
    redundancy_tolerance: 0.01  # drop candidates that are linear in 1 and better ones (0 = keep all)
    output_json: runs/feature_set.json
irl:
  ros__parameters:
    bags: [bags/CartPole-v1]
    epochs: 15
    timesteps_per_epoch: 10000
    retrain: warm
    stop_rel_gap: 0.05
    run_dir: runs/irl
