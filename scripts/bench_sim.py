"""Benchmark dock_sim: env throughput, render rate, and the task's ceiling.

Prints Markdown tables and writes results/bench/sim.json. Throughput is measured on one core
(numpy runs these element-wise kernels single-threaded); the single env and the batch are timed
side by side in this run, so their ratio holds even when the machine is busy.
"""

from __future__ import annotations

import argparse

import numpy as np

from benchlib import median_time, table, write
from dock_sim.ceiling import ceiling, evaluate_policy, toward_square
from dock_sim.render import Renderer, Scene
from dock_sim.world import BatchDockEnv, DockEnv, Outcome, WorldConfig


def batch_steps_per_s(n: int = 1000, steps: int = 300) -> float:
    env = BatchDockEnv(n, WorldConfig(), np.random.default_rng(0))
    env.reset()

    def run() -> None:
        for _ in range(steps):
            env.step(toward_square(env.obs))
            env.reset_done()

    return n * steps / median_time(run)


def single_steps_per_s(steps: int = 3000) -> float:
    env = DockEnv(WorldConfig(), np.random.default_rng(0))
    obs, _ = env.reset()

    def run() -> None:
        nonlocal obs
        for _ in range(steps):
            obs, _, terminated, truncated, _ = env.step(int(obs[0] <= 0))
            if terminated or truncated:
                obs, _ = env.reset()

    return steps / median_time(run)


def frames_per_s(scene: Scene, frames: int = 200) -> float:
    renderer = Renderer(scene=scene, rng=np.random.default_rng(0))
    starts = BatchDockEnv(frames, WorldConfig(), np.random.default_rng(1)).sample_poses(frames)

    def run() -> None:
        for i in range(frames):
            renderer.render(starts[:, i])

    return frames / median_time(run, repeats=3)


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()  # --help
    batch, single = batch_steps_per_s(), single_steps_per_s()
    noisy, busy = frames_per_s(Scene()), frames_per_s(Scene(distractors=True, blur_sigma=1.0))
    print(table('dock_sim speed (one core)', ['measure', 'value', 'target'], [
        ['batched env, 1,000 robots: robot-steps/s', batch, '>= 1,000,000'],
        ['single env: steps/s', single, ''],
        ['batch / single', batch / single, ''],
        ['render 640x480, noise on: frames/s', noisy, '>= 200'],
        ['render 640x480, noise, blur, distractors: frames/s', busy, ''],
    ]))
    limit = ceiling(WorldConfig(), trials=10_000)
    toward = evaluate_policy(toward_square, WorldConfig(), trials=10_000)
    toward_success = float(np.mean(toward == Outcome.DOCKED))
    print(table('Success from the start distribution (10,000 simulated trials each)',
                ['controller', 'success', '95% CI'], [
                    ['optimal policy (dynamic programming): the ceiling', limit.success,
                     f'+-{limit.ci95:.4f}'],
                    ['the same, as the model predicts it', limit.model_success, ''],
                    ['turn toward the square', toward_success,
                     f'+-{1.96 * (toward_success * (1 - toward_success) / 1e4) ** 0.5:.4f}'],
                ]))
    path = write('sim', {
        'batch_robot_steps_per_s': batch, 'single_steps_per_s': single,
        'render_fps_noise': noisy, 'render_fps_noise_blur_distractors': busy,
        'ceiling_success': limit.success, 'ceiling_ci95': limit.ci95,
        'ceiling_model_success': limit.model_success, 'toward_square_success': toward_success,
    })
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
