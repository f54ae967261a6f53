"""Why the SNN's PPO updates move its policy further than the ANN's: approx_kl, gradients, and per-layer KL.

    python benchmarks/ppo_kl.py [--steps 100000] [--seed 0] [--out runs/ppo_kl]

Two measurements, on the study's recipe (``examples/train.py``: drifting cube, multimodal input,
curriculum, demonstrations, the ``snn``/``ann`` blocks of ``spacearm_lab/hyperparams.yml``), for
``SNNPolicy`` and its ANN twin, same seed:

1. **In training.** Each policy trains ``--steps`` env steps with ``target_kl`` off (so nothing
   cuts an update short) and with the recipe's ``target_kl`` (0.05), and, as a candidate remedy,
   the SNN with its own critic encoder (``share_encoder=False``); per update the approx_kl (SB3's
   mean over the last epoch's minibatches) and clip fraction are read back from TensorBoard, and
   the epochs each update started (``PPO._n_updates``, which SB3 keeps out of TensorBoard) are
   counted.
2. **Per layer, on one rollout.** From each trained model, one rollout (``n_steps x n_envs``
   transitions) is collected and the PPO loss (``policy + vf_coef * value``, at ratio 1) is
   differentiated on it. For each parameter group (each hidden layer, the action readout, the
   value head, ``log_std``) the script reports the gradient norm and the approx_kl on the rollout
   after one step of that group alone, of the size Adam takes: ``lr * m_hat / (sqrt(v_hat) + eps)``
   with the model's saved Adam state (``adam``), and ``lr * sign(g)`` (Adam's first step,
   state-free: ``sign``). A step of a group moves the policy by about ``(d mu / d theta) * step``, so
   the per-group KL says where the SNN's extra movement comes from. On the SNN it then repeats the
   sign step with the surrogate slope scaled (the forward pass is unchanged; only the encoder's
   gradient direction moves) and with the readout's step scaled by ``1 / sum_t w_t`` (the readout
   reading the time-weighted spike trace normalized to [0, 1], as the ANN's readout reads ReLU
   activity of order 1).

Prints a table per measurement and writes ``<out>/ppo_kl.json``; figures are SNN / ANN ratios
measured in this run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from spacearm_lab import train  # the study's recipe

ROOT = Path(__file__).resolve().parents[1]

POLICIES = ("snn", "ann")
#: Surrogate slopes tried on the SNN, as multiples of its own.
SLOPE_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)


#: The training runs: name -> (policy, hyperparameter changes to its block, policy_kwargs changes).
RUNS = {
    "snn_no_target_kl": ("snn", {"target_kl": None}, {}),
    "ann_no_target_kl": ("ann", {"target_kl": None}, {}),
    "snn": ("snn", {}, {}),
    "ann": ("ann", {}, {}),
    "snn_own_critic_encoder": ("snn", {}, {"share_encoder": False}),
}


def train_run(name: str, args: argparse.Namespace) -> Path:
    """Train one of :data:`RUNS` with the study's recipe and its changes; return its folder (reused if done)."""
    run_dir = args.out / name
    if (run_dir / "summary.json").is_file():
        return run_dir
    policy, changes, policy_changes = RUNS[name]
    config = yaml.safe_load(train.HYPERPARAMS.read_text())
    config[policy].update(changes)
    config[policy]["policy_kwargs"] = {**config[policy].get("policy_kwargs", {}), **policy_changes}
    args.out.mkdir(parents=True, exist_ok=True)
    hyperparams = args.out / f"hyperparams_{name}.yml"
    hyperparams.write_text(yaml.safe_dump(config))
    epochs_started: list[int] = []   # PPO._n_updates after each update (not logged to TensorBoard)
    original = PPO.train

    def counted_train(model: PPO) -> None:
        original(model)
        epochs_started.append(model._n_updates)

    PPO.train = counted_train
    try:
            code = train.main(["--overwrite", "--policy", policy, "--seed", str(args.seed), "--total-timesteps",
                           str(args.steps), "--out", str(run_dir), "--hyperparams", str(hyperparams),
                           "--demo-episodes", str(args.demo_episodes), "--eval-episodes", "10", "--no-progress",
                           "--torch-threads", "1"])
    finally:
        PPO.train = original
    if code != 0:
        raise SystemExit(code)
    (run_dir / "epochs_started.json").write_text(json.dumps(epochs_started))
    return run_dir


def logged_updates(run_dir: Path) -> dict[str, np.ndarray]:
    """SB3's per-update training scalars of a run (``train/approx_kl``, ``train/clip_fraction``, ...)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, list[float]] = {}
    for events in sorted(run_dir.glob("tb/**/events.out.tfevents.*")):
        acc = EventAccumulator(str(events.parent))
        acc.Reload()
        for tag in ("train/approx_kl", "train/clip_fraction"):
            if tag in acc.Tags()["scalars"]:
                out.setdefault(tag, []).extend(e.value for e in acc.Scalars(tag))
    return {k: np.asarray(v) for k, v in out.items()}


class _NoCallback(BaseCallback):
    def _on_step(self) -> bool:
        return True


def collect_rollout(model: PPO, venv: VecNormalize) -> None:
    """Fill ``model.rollout_buffer`` with one rollout from ``venv`` (advantages and returns computed)."""
    model.set_env(venv)
    model._last_obs = venv.reset()
    model._last_episode_starts = np.ones(venv.num_envs, dtype=bool)
    callback = _NoCallback()
    callback.init_callback(model)
    model.rollout_buffer.reset()
    model.collect_rollouts(venv, callback, model.rollout_buffer, model.n_steps)


def parameter_groups(policy: th.nn.Module) -> dict[str, list[th.nn.Parameter]]:
    """Named groups: each actor hidden layer, the action readout, the value head, ``log_std``."""
    groups = {f"hidden{k + 1}": list(layer.parameters()) for k, layer in enumerate(policy.mlp_extractor.actor.layers)}
    groups["action readout"] = list(policy.action_net.parameters())
    groups["value head"] = list(policy.value_net.parameters())
    groups["log_std"] = [policy.log_std]
    return groups


def ppo_loss(model: PPO, data, terms: str = "both") -> th.Tensor:
    """SB3's PPO loss on one batch at ratio 1 (policy surrogate + vf_coef * value), without the clip terms
    (they do not act at ratio 1) and without entropy (``ent_coef`` is 0 in the study).

    :param terms: ``"both"``, ``"policy"`` (the surrogate alone) or ``"value"`` (``vf_coef * value`` alone)
    """
    values, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
    adv = data.advantages
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    ratio = th.exp(log_prob - data.old_log_prob)
    policy_loss = -(adv * ratio).mean()
    value_loss = model.vf_coef * th.nn.functional.mse_loss(data.returns, values.flatten())
    return {"both": policy_loss + value_loss, "policy": policy_loss, "value": value_loss}[terms]


def approx_kl(model: PPO, data) -> float:
    """SB3's estimator of KL(old || new) on the batch: ``mean((r - 1) - log r)``."""
    with th.no_grad():
        _, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
        log_ratio = log_prob - data.old_log_prob
        return float(((th.exp(log_ratio) - 1) - log_ratio).mean())


def adam_step(optimizer: th.optim.Adam, param: th.nn.Parameter, lr: float) -> th.Tensor:
    """The step Adam would take on ``param`` with its saved state and the current gradient."""
    group = optimizer.param_groups[0]
    beta1, beta2 = group["betas"]
    state = optimizer.state.get(param, {})
    step = float(state.get("step", 0)) + 1
    m = state.get("exp_avg", th.zeros_like(param)) * beta1 + (1 - beta1) * param.grad
    v = state.get("exp_avg_sq", th.zeros_like(param)) * beta2 + (1 - beta2) * param.grad**2
    m_hat, v_hat = m / (1 - beta1**step), v / (1 - beta2**step)
    return -lr * m_hat / (v_hat.sqrt() + group["eps"])


def group_probe(model: PPO, data, groups: dict[str, list[th.nn.Parameter]], scale: dict[str, float] | None = None,
                terms: str = "both") -> dict[str, dict[str, float]]:
    """Per group: gradient norm, and approx_kl after an ``adam`` / ``sign`` step of that group alone
    (the gradient of :func:`ppo_loss` with ``terms``)."""
    lr = model.policy.optimizer.param_groups[0]["lr"]
    model.policy.optimizer.zero_grad()
    ppo_loss(model, data, terms).backward()
    out = {}
    for name, params in groups.items():
        row = {"grad_norm": float(th.sqrt(sum((p.grad**2).sum() for p in params)))}
        factor = (scale or {}).get(name, 1.0)
        for kind in ("adam", "sign"):
            saved = [p.detach().clone() for p in params]
            with th.no_grad():
                for p in params:
                    p += factor * (adam_step(model.policy.optimizer, p, lr) if kind == "adam" else -lr * th.sign(p.grad))
            row[f"kl_{kind}"] = approx_kl(model, data)
            with th.no_grad():
                for p, s in zip(params, saved, strict=True):
                    p.copy_(s)
        out[name] = row
    model.policy.optimizer.zero_grad()
    return out


def neurons(policy: th.nn.Module) -> list[th.nn.Module]:
    return [layer.neuron for layer in policy.mlp_extractor.actor.layers]


def probe_model(run_dir: Path, policy_name: str, args: argparse.Namespace) -> dict:
    """Collect one rollout from a trained model and probe it (``--seed + 50_000`` env seeds)."""
    run_args = train.parse_args(["--policy", policy_name, "--seed", str(args.seed + 50_000)])
    stage = json.loads((run_dir / "summary.json").read_text())["final_stage"]
    venv = VecNormalize.load(str(run_dir / "final_vecnormalize.pkl"), train.make_venv(run_args, stage, args.seed + 50_000))
    venv.training = False
    model = PPO.load(run_dir / "final_model.zip", env=venv, device="cpu")
    th.manual_seed(args.seed)
    collect_rollout(model, venv)
    data = next(model.rollout_buffer.get(batch_size=None))
    groups = parameter_groups(model.policy)
    result = {"groups": group_probe(model, data, groups)}
    for terms in ("policy", "value"):  # the shared encoder's first layer, moved by each loss term alone
        result[f"hidden1_{terms}_loss"] = group_probe(model, data, {"hidden1": groups["hidden1"]}, terms=terms)["hidden1"]
    with th.no_grad():
        mu = model.policy.get_distribution(data.observations).distribution.mean
    result["action_mean_abs"] = float(mu.abs().mean())
    result["log_std"] = model.policy.log_std.detach().tolist()
    if policy_name == "snn":
        base = [n.slope for n in neurons(model.policy)]
        result["slopes"] = {}
        for factor in SLOPE_FACTORS:
            for n, s in zip(neurons(model.policy), base, strict=True):
                n.slope = s * factor
            result["slopes"][factor] = group_probe(model, data, {"hidden1": groups["hidden1"]})["hidden1"]
        for n, s in zip(neurons(model.policy), base, strict=True):
            n.slope = s
        weights = model.policy.action_net.integrator.readout_weights(model.policy.num_steps, th.float32)
        total = float(weights[1]) if weights is not None else 1.0
        result["readout_weight_sum"] = total
        result["normalized_readout"] = group_probe(model, data, {"action readout": groups["action readout"]},
                                                   {"action readout": 1.0 / total})["action readout"]
        with th.no_grad():
            spikes = model.policy.mlp_extractor.actor(model.policy.extract_features(data.observations,
                                                                                   model.policy.pi_features_extractor))
            trace = (weights[0] @ spikes.reshape(spikes.shape[0], -1)).reshape(spikes.shape[1:])
        result["readout_input_rms"] = float(trace.pow(2).mean().sqrt())
    else:
        with th.no_grad():
            hidden = model.policy.mlp_extractor.forward_actor(model.policy.extract_features(
                data.observations, model.policy.pi_features_extractor))
        result["readout_input_rms"] = float(hidden.pow(2).mean().sqrt())
    venv.close()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="env steps each policy trains")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demo-episodes", type=int, default=train.TrainArgs.demo_episodes,
                        help="scripted-expert episodes each run starts from (default: train.py's)")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo_kl"))
    args = parser.parse_args(argv)
    th.set_num_threads(1)

    report: dict = {"steps": args.steps, "seed": args.seed, "training": {}, "probe": {}}
    n_epochs = yaml.safe_load(train.HYPERPARAMS.read_text())["snn"]["n_epochs"]
    for name in RUNS:
        run_dir = train_run(name, args)
        logged = logged_updates(run_dir)
        kl = logged["train/approx_kl"]
        epochs = np.diff([0, *json.loads((run_dir / "epochs_started.json").read_text())])
        report["training"][name] = {
            "updates": int(len(kl)), "approx_kl_mean": float(kl.mean()), "approx_kl_median": float(np.median(kl)),
            "approx_kl_last10": float(kl[-10:].mean()),
            "clip_fraction_mean": float(logged["train/clip_fraction"].mean()),
            "epochs_per_update": float(epochs.mean()), "epochs_max": n_epochs,
            "lifted_rate": json.loads((run_dir / "summary.json").read_text())["lifted_rate"],
        }
    for policy in POLICIES:
        report["probe"][policy] = probe_model(args.out / f"{policy}_no_target_kl", policy, args)

    training = report["training"]
    print(f"1. in training ({args.steps} env steps, seed {args.seed}): approx_kl per update (SB3's mean over "
          "its last epoch's minibatches), clip fraction, epochs started of " + str(n_epochs))
    print(f"{'run':24} {'updates':>7} {'mean':>8} {'median':>8} {'last 10':>8} {'clip frac':>9} {'epochs':>6} "
          f"{'lift (10 ep.)':>13}")
    for name, t in training.items():
        print(f"{name:24} {t['updates']:>7} {t['approx_kl_mean']:>8.4f} {t['approx_kl_median']:>8.4f} "
              f"{t['approx_kl_last10']:>8.4f} {t['clip_fraction_mean']:>9.3f} {t['epochs_per_update']:>6.2f} "
              f"{t['lifted_rate']:>13.0%}")
    for suffix, label in (("_no_target_kl", "target_kl off"), ("", "target_kl 0.05 (the recipe)")):
        s_, a_ = training[f"snn{suffix}"], training[f"ann{suffix}"]
        print(f"SNN / ANN, {label}: approx_kl mean {s_['approx_kl_mean'] / a_['approx_kl_mean']:.2f}x, "
              f"median {s_['approx_kl_median'] / a_['approx_kl_median']:.2f}x; epochs "
              f"{s_['epochs_per_update'] / a_['epochs_per_update']:.2f}x")

    p_snn, p_ann = report["probe"]["snn"], report["probe"]["ann"]
    print("\n2. one step of one parameter group on a rollout of each trained model (approx_kl after the step)")
    print(f"{'group':16} {'|g| snn':>9} {'|g| ann':>9} {'adam snn':>9} {'adam ann':>9} {'ratio':>6} "
          f"{'sign snn':>9} {'sign ann':>9} {'ratio':>6}")
    for name in p_snn["groups"]:
        s, a = p_snn["groups"][name], p_ann["groups"].get(name)
        if a is None:
            continue
        print(f"{name:16} {s['grad_norm']:>9.3g} {a['grad_norm']:>9.3g} {s['kl_adam']:>9.2e} {a['kl_adam']:>9.2e} "
              f"{s['kl_adam'] / max(a['kl_adam'], 1e-30):>6.1f} {s['kl_sign']:>9.2e} {a['kl_sign']:>9.2e} "
              f"{s['kl_sign'] / max(a['kl_sign'], 1e-30):>6.1f}")
    for terms in ("policy", "value"):
        s, a = p_snn[f"hidden1_{terms}_loss"], p_ann[f"hidden1_{terms}_loss"]
        print(f"{'hidden1, ' + terms:16} {s['grad_norm']:>9.3g} {a['grad_norm']:>9.3g} {s['kl_adam']:>9.2e} "
              f"{a['kl_adam']:>9.2e} {s['kl_adam'] / max(a['kl_adam'], 1e-30):>6.1f} {s['kl_sign']:>9.2e} "
              f"{a['kl_sign']:>9.2e} {s['kl_sign'] / max(a['kl_sign'], 1e-30):>6.1f}")
    print(f"readout input RMS: SNN {p_snn['readout_input_rms']:.3f} (time-weighted spike trace, weights sum "
          f"{p_snn['readout_weight_sum']:.3f}) vs ANN {p_ann['readout_input_rms']:.3f} (ReLU activity): "
          f"{p_snn['readout_input_rms'] / p_ann['readout_input_rms']:.2f}x")
    print(f"action readout, sign step scaled by 1/{p_snn['readout_weight_sum']:.3f}: approx_kl "
          f"{p_snn['normalized_readout']['kl_sign']:.2e} "
          f"({p_snn['normalized_readout']['kl_sign'] / max(p_ann['groups']['action readout']['kl_sign'], 1e-30):.1f}x ANN)")
    print("SNN hidden1, surrogate slope scaled (sign step): " + ", ".join(
        f"x{f}: |g| {r['grad_norm']:.3g} kl {r['kl_sign']:.2e}" for f, r in p_snn["slopes"].items()))
    (args.out / "ppo_kl.json").write_text(json.dumps(report, indent=2))
    print(f"wrote {args.out / 'ppo_kl.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
