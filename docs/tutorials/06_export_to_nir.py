"""Tutorial 6: export a trained spiking policy to NIR, read it back, and check that nothing changed.

NIR (the Neuromorphic Intermediate Representation) is how a trained SNN reaches neuromorphic
hardware and the other SNN simulators. This script trains a small multimodal SNN with
``reset_mechanism="zero"`` (NIR's LIF resets to a potential; it has no reset by subtraction), or
takes a trained one with ``--model``, exports its actor with its ``VecNormalize`` statistics
folded in, writes the ``.nir`` file, reads it back into :class:`sb3_snn.export.NIRActor`, and
compares the two on observations of the task: actions, spikes and the energy estimate.

    python docs/tutorials/06_export_to_nir.py                          # 20,000 env steps, ~1 min
    python docs/tutorials/06_export_to_nir.py --model results/nir      # the committed model
    SPACEARM_TUTORIAL_TIMESTEPS=256 python docs/tutorials/06_export_to_nir.py   # a smoke test
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import nir
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy")
from sb3_snn.activity import ActivityRecorder
from sb3_snn.energy import estimate_policy_energy
from sb3_snn.export import ObservationNormalization, export_actor, load_actor, policy_actions, save_graph


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 20_000)),
                        help="env steps of training when no --model is given "
                             "(default: $SPACEARM_TUTORIAL_TIMESTEPS or 20000)")
    parser.add_argument("--model", type=Path, default=None,
                        help="a folder with final_model.zip and final_vecnormalize.pkl (e.g. results/nir) "
                             "instead of training")
    parser.add_argument("--observations", type=int, default=1000, help="task observations to compare on")
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_06"), help="output folder")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    th.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)

    # 1. A trained SNN and the VecNormalize it was trained behind: trained here (zero reset), or loaded.
    env = make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed, env_kwargs={"stage": 1})
    if args.model is None:
        venv = VecNormalize(env, gamma=0.98)
        n_steps = max(64, min(1024, args.total_timesteps))
        model = PPO("SNNPolicy", venv, n_steps=n_steps, batch_size=min(256, n_steps), gamma=0.98, seed=args.seed,
                    device="cpu", policy_kwargs={"neuron_kwargs": {"reset_mechanism": "zero"}, "log_std_init": -0.5})
        model.learn(args.total_timesteps, progress_bar=True)
    else:
        venv = VecNormalize.load(str(args.model / "final_vecnormalize.pkl"), env)  # (a pickle: trusted files only)
        model = PPO.load(args.model / "final_model.zip", device="cpu")
    venv.training, venv.norm_reward = False, False

    # 2. Observations of the task, raw (the exported graph takes them raw: the normalisation is folded in).
    obs, raw = venv.reset(), []
    while len(raw) < args.observations:
        raw.append(venv.get_original_obs()[0])
        obs, *_ = venv.step(model.predict(obs, deterministic=True)[0])
    raw = np.array(raw)

    # 3. Export, write, read back.
    graph = export_actor(model, venv)
    path = save_graph(args.out / "actor.nir", graph)
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB): {' -> '.join(graph.nodes)}")
    print(f"metadata: dt {graph.metadata['dt']} s, {graph.metadata['num_steps']} steps, readout "
          f"{graph.metadata['readout']!r}, reset {graph.metadata['reset_mechanism']!r}, exact {graph.metadata['exact']}")
    for name, node in nir.read(str(path)).nodes.items():
        if isinstance(node, (nir.LIF, nir.LI)):
            print(f"  {name}: tau {node.tau[0]:.6g} s, r {node.r[0]:.6g}" +
                  (f", v_threshold {node.v_threshold[0]:g}, v_reset {node.v_reset[0]:g}" if isinstance(node, nir.LIF) else ""))
    actor = load_actor(path)

    # 4. Compare on the task's observations: actions (float64 and the deployed float32 predict),
    #    the first layer's spikes, and the energy estimate.
    expected = policy_actions(model, raw, venv)
    got, spikes, _ = actor.run(th.as_tensor(raw))
    deployed = model.predict(venv.normalize_obs(raw).astype(np.float32), deterministic=True)[0]
    x = th.as_tensor(ObservationNormalization.from_vec_normalize(venv)(raw))
    model.policy.to(th.float64)
    with th.no_grad():
        policy_spikes = model.policy.mlp_extractor.actor.layers[0](x, model.policy.num_steps)
    with ActivityRecorder().attach(model.policy) as recorder, th.no_grad():
        model.policy.action_net(model.policy.mlp_extractor.forward_actor(x))
    policy_energy = estimate_policy_energy(recorder, model.policy, batch_size=1)
    model.policy.to(th.float32)
    graph_energy = actor.energy(th.as_tensor(raw))
    print(f"on {len(raw)} task observations:")
    print(f"  actions, policy (float64) vs graph: max |difference| {np.abs(expected - got.numpy()).max():.2e}")
    print(f"  actions, predict (float32, clipped) vs graph: max |difference| "
          f"{np.abs(deployed - np.clip(got.numpy(), -1, 1)).max():.2e}")
    print(f"  spikes of the LIF layer that differ: {int((spikes[0] != policy_spikes).sum())} of {spikes[0].numel()} "
          f"(spike rate {float(spikes[0].mean()):.3f})")
    print(f"  energy per inference: policy {policy_energy.energy_j * 1e9:.2f} nJ, graph "
          f"{graph_energy.energy_j / len(raw) * 1e9:.2f} nJ")


if __name__ == "__main__":
    main()
