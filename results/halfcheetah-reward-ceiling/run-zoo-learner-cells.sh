#!/bin/bash
# HalfCheetah-v5: the zoo-recipe learner of run-zoo-learner.sh (normalize_observations on), 3e5 env steps, on the
# rewards two grid cells learned (results/mujoco-2026-12-16, seed 0: linear, whose largest weight is rootx.velocity,
# and proposed, rootz.velocity^2 and ffoot.velocity), each with its cell's seed; the true reward's figure is
# run-zoo-learner.sh 300000's. Two processes side by side. Output: bench-zoo-learner-cell-{linear,proposed}.txt.
cd "$(dirname "$0")/../.." || exit 1
out=results/halfcheetah-reward-ceiling
cells=results/mujoco-2026-12-16/cells
L=(--learner normalize_observations=true n_envs=1 gamma=0.98 batch_size=64 'net_arch=[256,256]'
   policy_learning_rate=2.0633e-05 n_steps=512 ent_coef=0.000401762 clip_range=0.1 n_epochs=20 gae_lambda=0.92
   max_grad_norm=0.8 vf_coef=0.58096 'policy_kwargs={"log_std_init":-2,"ortho_init":false,"activation_fn":"relu"}')
B="nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env HalfCheetah-v5 --steps 300000 --skip-true"
for method in linear proposed; do
  $B --cell "$cells/HalfCheetah-v5-$method-seed0.json" "${L[@]}" > "$out/bench-zoo-learner-cell-$method.txt" &
done
wait
