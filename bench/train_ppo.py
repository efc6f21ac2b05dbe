"""Train the robot with PPO (Stable-Baselines3 / sb3-contrib) in Steakhouse-v0 at a small budget,
then compare it with "always stay", a random robot and the project's planners on ticks to finish.

Needs a trainer venv beside the project's (the project does not depend on torch):

    python -m venv /work/rlvenv && /work/rlvenv/bin/pip install torch stable-baselines3 sb3-contrib
    STEAKHOUSE_PURE=1 /work/rlvenv/bin/pip install -e .
    /work/rlvenv/bin/python bench/train_ppo.py --timesteps 150000 --max-seconds 480

The policy trains on the development seeds' layout with MaskablePPO (the env's action_masks())
and is evaluated deterministically on the development episode seeds and, beside them, on
held-out episode seeds it never saw; every training parameter is fixed before the held-out
episodes are run. An episode that does not finish counts its horizon as its ticks.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from steakhouse.agents.registry import make_policy
from steakhouse.domain.seeding import make_rng
from steakhouse.envs import RobotEnv
from steakhouse.sim.episode import run_episode

Policy = Callable[[RobotEnv, Any, np.random.Generator], int]


def seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def evaluate(make_env: Callable[[], RobotEnv], policy: Policy, episode_seeds: list[int]) -> dict[str, Any]:
    """Ticks to finish (horizon if unfinished), completion and return per episode seed."""
    ticks, completed, returns = [], [], []
    for seed in episode_seeds:
        env = make_env()
        obs, _ = env.reset(seed=seed)
        rng = make_rng(seed, "robot")
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(env, obs, rng))
            total += float(reward)
            done = terminated or truncated
        stats = info["episode_stats"]
        ticks.append(stats["ticks"])
        completed.append(bool(stats["completed"]))
        returns.append(total)
    return {
        "ticks_mean": float(np.mean(ticks)),
        "ticks_sd": float(np.std(ticks, ddof=1)) if len(ticks) > 1 else 0.0,
        "completed": float(np.mean(completed)),
        "return_mean": float(np.mean(returns)),
        "ticks": ticks,
    }


def planner_ticks(layout: str, planner: str, episode_seeds: list[int]) -> dict[str, Any]:
    env = RobotEnv(layout=layout)
    k = env.kitchen
    ticks = [run_episode(k, make_policy(planner, k, {}), s).timesteps for s in episode_seeds]
    return {"ticks_mean": float(np.mean(ticks)), "ticks_sd": float(np.std(ticks, ddof=1)), "ticks": ticks}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layout", default="island_1")
    p.add_argument("--reward", default="shaped", choices=["time", "shaped", "dishes"])
    p.add_argument("--timesteps", type=int, default=150_000, help="training budget in env steps")
    p.add_argument("--max-seconds", type=float, default=480.0, help="stop training after this wall time")
    p.add_argument("--n-envs", type=int, default=4)
    p.add_argument("--n-steps", type=int, default=512, help="rollout length per env between updates")
    p.add_argument("--n-epochs", type=int, default=4, help="passes over each rollout")
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--seed", type=int, default=0, help="the trainer's seed")
    p.add_argument("--dev-seeds", default="0-9", help="episode seeds of the development split")
    p.add_argument("--heldout-seeds", default="1000-1009", help="episode seeds never used in development")
    p.add_argument("--planners", default="greedy,fov_aware", help="planners to compare with ('' for none)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)

    import torch
    from sb3_contrib import MaskablePPO
    from sb3_contrib.common.maskable.utils import get_action_masks
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)  # a shared machine: one core for the network

    def make_env() -> RobotEnv:
        return RobotEnv(layout=args.layout, reward=args.reward, flatten=True)

    class WallClock(BaseCallback):
        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.deadline = time.monotonic() + seconds

        def _on_step(self) -> bool:
            return time.monotonic() < self.deadline

    train = make_vec_env(make_env, n_envs=args.n_envs, seed=args.seed)
    model = MaskablePPO(
        "MlpPolicy",
        train,
        n_steps=args.n_steps,
        batch_size=256,
        n_epochs=args.n_epochs,
        learning_rate=args.learning_rate,
        gamma=0.99,
        ent_coef=0.01,
        policy_kwargs={"net_arch": [128, 128]},
        seed=args.seed,
        verbose=0,
    )
    started = time.monotonic()
    model.learn(total_timesteps=args.timesteps, callback=WallClock(args.max_seconds))
    train_seconds = time.monotonic() - started

    def ppo(env: RobotEnv, obs: Any, rng: np.random.Generator) -> int:
        action, _ = model.predict(obs, deterministic=True, action_masks=get_action_masks(env))
        return int(action)

    def stay(env: RobotEnv, obs: Any, rng: np.random.Generator) -> int:
        return 4

    def random(env: RobotEnv, obs: Any, rng: np.random.Generator) -> int:
        return int(rng.integers(6))

    out: dict[str, Any] = {
        "layout": args.layout,
        "reward": args.reward,
        "trainer": (
            f"sb3-contrib MaskablePPO (MlpPolicy 128x128, n_steps {args.n_steps} x {args.n_envs} envs, batch 256, "
            f"{args.n_epochs} epochs, learning rate {args.learning_rate})"
        ),
        "timesteps": int(model.num_timesteps),
        "train_seconds": round(train_seconds, 1),
        "splits": {},
    }
    for split, text in (("dev", args.dev_seeds), ("heldout", args.heldout_seeds)):
        episode_seeds = seeds(text)
        baselines = (("ppo", ppo), ("stay", stay), ("random", random))
        rows = {name: evaluate(make_env, fn, episode_seeds) for name, fn in baselines}
        for planner in filter(None, args.planners.split(",")):
            rows[planner] = planner_ticks(args.layout, planner, episode_seeds)
        out["splits"][split] = {"seeds": text, "policies": rows}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{out['trainer']}, reward {args.reward!r}, layout {args.layout}")
    print(f"trained {out['timesteps']} env steps in {out['train_seconds']} s")
    print(f"{'policy':10} {'split':8} {'ticks to finish':>18} {'completed':>10} {'return':>8}")
    for split, data in out["splits"].items():
        for name, row in data["policies"].items():
            done = f"{row['completed']:.0%}" if "completed" in row else "-"
            ret = f"{row['return_mean']:.2f}" if "return_mean" in row else "-"
            print(f"{name:10} {split:8} {row['ticks_mean']:>10.1f} ± {row['ticks_sd']:<5.1f} {done:>10} {ret:>8}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
