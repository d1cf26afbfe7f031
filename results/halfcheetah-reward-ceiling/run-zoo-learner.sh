#!/bin/bash
# HalfCheetah-v5: a learner with the expert's zoo PPO settings (task table expert.hyperparams: 1 env x 512 steps,
# batch 64, lr 2.0633e-05, 20 epochs, gamma 0.98, GAE 0.92, clip 0.1, [256, 256] ReLU, log_std_init -2) and
# normalize_observations (the expert also normalised its rewards; this learner does not), on the true reward,
# seed 0, for STEPS env steps (first argument, default 1e6). Output: bench-zoo-learner-<STEPS>.txt beside this
# file; progress lines on stderr.
# 2026-12-22 (eighteenth session): run with 300000 only (280 env steps/s on average on this 2-core VM, so 1e6
# would take about an hour).
# 2026-12-22 (nineteenth session): run with 1000000 (03:24-04:12 UTC, 300-605 env steps/s beside other jobs): 4765.07,
# normalised 0.781.
steps="${1:-1000000}"
cd "$(dirname "$0")/../.." || exit 1
exec nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env HalfCheetah-v5 --steps "$steps" --seeds 0 \
    --learner normalize_observations=true n_envs=1 gamma=0.98 batch_size=64 'net_arch=[256,256]' \
    policy_learning_rate=2.0633e-05 n_steps=512 ent_coef=0.000401762 clip_range=0.1 n_epochs=20 gae_lambda=0.92 \
    max_grad_norm=0.8 vf_coef=0.58096 'policy_kwargs={"log_std_init":-2,"ortho_init":false,"activation_fn":"relu"}' \
    > "results/halfcheetah-reward-ceiling/bench-zoo-learner-$steps.txt"
