#!/bin/bash
# HalfCheetah-v5 grid cells (linear, proposed; seed 0) with the expert's zoo PPO recipe as the IRL loop's learner
# (the learner of results/halfcheetah-reward-ceiling/run-zoo-learner.sh: 1 env x 512 steps, batch 64, lr 2.0633e-05,
# 20 epochs, gamma 0.98, GAE 0.92, clip 0.1, [256, 256] ReLU, log_std_init -2, normalize_observations), the grid's
# budget otherwise (20 epochs x 5e4 steps). The task table's learner is unchanged; these cells keep their own folder.
cd "$(dirname "$0")/../.." || exit 1
exec nice -n 5 .venv/bin/feature4irl experiments --tasks HalfCheetah-v5 --methods linear proposed --seeds "${@:-0}" \
    --workers 2 --name halfcheetah-zoo-learner \
    --learner normalize_observations=true n_envs=1 gamma=0.98 batch_size=64 'net_arch=[256,256]' \
    policy_learning_rate=2.0633e-05 n_steps=512 ent_coef=0.000401762 clip_range=0.1 n_epochs=20 gae_lambda=0.92 \
    max_grad_norm=0.8 vf_coef=0.58096 'policy_kwargs={"log_std_init":-2,"ortho_init":false,"activation_fn":"relu"}'
# 2026-12-22 (twenty-first session): seed 2's proposed cell alone (08:59-10:40 UTC, beside an AIRL run), the
# command above with --methods proposed --seeds 2 --workers 1. Its linear cell was stopped at epoch 2 (not run).
# 2026-12-22 (twenty-second session): seed 2's linear cell (--methods linear --seeds 2 --workers 1, 11:20-12:43 UTC),
# resumed from its two checkpointed epochs.
