"""`embodied train`: the supervised stage, the equilibrium rounds, the world model, LoRA over any model."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from embodied.cli.common import DATA_HELP, VIRTUALHOME_SUITE, subcommand, virtualhome_suite
from embodied.errors import UsageError
from embodied.paths import ASSETS_DIR
from embodied.tasks.suites import SUITES, Suite


def cmd_train(args: argparse.Namespace) -> int:
    """Train a planner model; the whole config is a dataclass, the flags override a few fields.
    `all` trains the three default checkpoints in order into --out (default: assets/checkpoints;
    with --suite virtualhome, runs/train/virtualhome)."""
    if args.epochs is not None and args.epochs <= 0:
        raise UsageError(f"--epochs must be more than 0, not {args.epochs}")
    for flag, value in (("--rounds", args.rounds), ("--tasks-per-round", args.tasks_per_round), ("--max-examples", args.max_examples)):
        if value is not None and value < 1:
            raise UsageError(f"{flag} must be 1 or more, not {value}")
    if args.curriculum < 0 or args.subwords < 0:
        raise UsageError(f"--curriculum and --subwords must be 0 or more, not {args.curriculum} and {args.subwords}")
    if args.state_variants is not None and (
        args.state_variants < 0 or args.stage != "world-model" or args.model or args.suite == Suite.VIRTUALHOME
    ):
        raise UsageError(f"--state-variants is 0 or more, for train world-model on the procedural houses without --model; "
                         f"not {args.state_variants} for {args.stage}")  # fmt: skip
    if args.suite != Suite.VIRTUALHOME and (args.dataset or args.data):
        raise UsageError("--dataset and --data name the VirtualHome suite and data: give them with --suite virtualhome")
    runs = Path("runs/train/virtualhome" if args.suite == Suite.VIRTUALHOME else "runs/train")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():  # before minutes of building data
        raise UsageError(f"--out {args.out} is a file; give a folder for the checkpoint")
    if args.model is not None:
        return _train_lora(args)
    if args.stage == "all":
        root = Path(args.out or (runs if args.suite == Suite.VIRTUALHOME else ASSETS_DIR / "checkpoints"))
        first = _train_supervised(args, runs / "supervised-first")
        supervised = _train_supervised(argparse.Namespace(**{**vars(args), "epochs": None}), root / "planner-supervised", init=first)
        _train_rounds(args, supervised, root / "planner-equilibrium")
        _train_world_model(args, root / "world-model", None, None)  # as committed: without the rounds' pairs (--pairs adds them)
        return 0
    if args.stage == "supervised":
        _train_supervised(args, Path(args.out or runs / "supervised"), Path(args.init) if args.init else None)
    elif args.stage == "world-model":
        _train_world_model(args, Path(args.out or runs / "world-model"), Path(args.pairs) if args.pairs else None, args.init)
    else:
        init = Path(args.init or runs / "supervised")
        if not init.is_dir():
            suite = " --suite virtualhome" if args.suite == Suite.VIRTUALHOME else ""
            raise UsageError(f"--init {init} is not a checkpoint folder; train one with `embodied train supervised{suite}`")
        _train_rounds(args, init, Path(args.out or runs / "equilibrium"))
    return 0


def _training_data(args: argparse.Namespace, **fields: int) -> dict:
    """`{"data": ...}` for a training config: the VirtualHome suite's train split with `--suite
    virtualhome`; the procedural houses with `--curriculum N` drafts each; else nothing (the
    config's own procedural houses). `fields` override the data's."""
    if args.suite != Suite.VIRTUALHOME:
        if not args.curriculum:
            return {}
        from planner.training.procedural_tasks import TrainingData

        return {"data": TrainingData(curriculum_per_house=args.curriculum, **fields)}
    if args.curriculum:
        raise UsageError("--curriculum draws procedural tasks; the VirtualHome suite has none yet")
    from planner.training.virtualhome_tasks import VirtualHomeTrainingData

    return {"data": VirtualHomeTrainingData(suite_dir=str(virtualhome_suite(args.data, args.dataset)), **fields)}


def _train_supervised(args: argparse.Namespace, out: Path, init: Path | None = None) -> Path:
    """The supervised stage from scratch, or (`init`) its continuation (`planner.training.supervised.continued`)."""
    from dataclasses import replace

    from planner.training.supervised import TrainConfig, continued, train_supervised

    cfg = TrainConfig(out=str(out), seed=args.seed, device=args.device, subwords=args.subwords, **_training_data(args))
    if init is not None:
        cfg = continued(cfg, str(init))
    out = train_supervised(replace(cfg, epochs=args.epochs) if args.epochs is not None else cfg)
    return _trained(out, ("parameters", "steps", "tokens_per_s", "wall_s", "final_val_loss"))


def _train_lora(args: argparse.Namespace) -> int:
    """LoRA adapters over `--model`: the supervised stage, the equilibrium rounds (`--init` a supervised adapter) or the world model."""
    if args.stage == "all":
        raise UsageError("--model trains one stage at a time: supervised, then planner --init ADAPTER, then world-model")
    if args.suite != Suite.PROCEDURAL or args.curriculum or args.subwords or (args.init and args.stage != "planner"):
        raise UsageError("--model takes the procedural training data as it is: leave out --suite, --curriculum and --subwords "
                         "(and --init, except for planner: the supervised adapter the rounds go on training)")  # fmt: skip
    if args.stage == "planner" and (args.epochs is not None or args.max_examples is not None):
        raise UsageError("train planner --model runs one epoch a round over that round's examples: give --rounds and "
                         "--tasks-per-round, not --epochs or --max-examples")  # fmt: skip
    from planner.training.lora import LoraTrainConfig

    epochs = {"epochs": args.epochs} if args.epochs is not None else {}
    out = args.out or f"runs/train/lora{'' if args.stage == 'supervised' else '-' + args.stage}"
    cfg = LoraTrainConfig(model=args.model, out=str(out), r=args.lora_r, qlora=args.qlora, max_examples=args.max_examples,
                          device=args.device, seed=args.seed, **epochs)  # fmt: skip
    if args.stage == "planner":
        from planner.training.lora_rounds import LoraRoundsConfig, train_lora_rounds

        rounds = LoraRoundsConfig(model=args.model, init=args.init, out=str(out), r=args.lora_r, qlora=args.qlora, device=args.device,
                                  seed=args.seed, **_round_counts(args))  # fmt: skip
        written, keys = train_lora_rounds(rounds), ("rounds", "trainable_parameters", "steps", "first_loss", "final_loss")
        use = f"plan with --planner equilibrium --model {args.model} --lora {written}"
    elif args.stage == "world-model":
        from planner.training.world_model import WorldModelConfig, train_world_model_lora

        written = train_world_model_lora(cfg, WorldModelConfig(pairs=args.pairs, pairs_from=args.pairs_from))
        keys = ("examples", "trainable_parameters", "steps", "wall_s", "first_loss", "final_loss")
        use = f"judge with --world-model {written}"
    else:
        from planner.training.lora import train_lora

        written, keys = train_lora(cfg), ("examples", "trainable_parameters", "steps", "wall_s", "first_loss", "final_loss")
        use = f"plan with --model {args.model} --lora {written}; go on with `embodied train planner --model {args.model} --init {written}`"
    manifest = json.loads((Path(written) / "manifest.json").read_text())
    print(json.dumps({k: manifest[k] for k in keys if k in manifest}, indent=2, default=str))
    print(f"wrote {written}/: the adapter, manifest.json and its plots; {use}")
    return 0


def _round_counts(args: argparse.Namespace) -> dict:
    """The rounds config's fields the flags set: `rounds`, `tasks_per_round`."""
    return {k: v for k, v in (("rounds", args.rounds), ("tasks_per_round", args.tasks_per_round)) if v is not None}


def _train_rounds(args: argparse.Namespace, init: Path, out: Path) -> Path:

    from planner.training.equilibrium_rounds import EquilibriumConfig, train_equilibrium

    cfg = EquilibriumConfig(init=str(init), out=str(out), seed=args.seed, **_training_data(args), **_round_counts(args))
    return _trained(train_equilibrium(cfg), ("parameters", "rounds"))


def _train_world_model(args: argparse.Namespace, out: Path, pairs: Path | None, init: str | None) -> Path:
    """The world model from scratch, or (`init`, a world-model checkpoint) one more epoch of it."""
    from dataclasses import replace

    from planner.training.world_model import WorldModelConfig, train_world_model

    for flag, folder, kind in (("--init", init, "world_model"), ("--pairs-from", args.pairs_from, "planner")):  # before minutes of data
        manifest = Path(folder or "") / "manifest.json"
        if folder is not None and (not manifest.is_file() or json.loads(manifest.read_text()).get("kind") != kind):
            raise UsageError(f"{flag} {folder} is not a {kind.replace('_', '-')} checkpoint (no manifest.json of kind {kind})")
    variants = args.state_variants or 0  # without --curriculum: the committed world model's data with these variants
    data = _training_data(args, state_variants=variants) or {"data": replace(WorldModelConfig().data, state_variants=variants)}
    cfg = WorldModelConfig(seed=args.seed, pairs=str(pairs) if pairs else None, pairs_from=args.pairs_from, **data)
    train = replace(cfg.train, out=str(out), device=args.device)
    if init:  # one more epoch at the rate the planner's second stage goes on with (`supervised.continued`)
        train = replace(train, init=init, epochs=1.0, lr=5e-4, warmup_steps=20)
    train = replace(train, **({"epochs": args.epochs} if args.epochs is not None else {}))
    keys = ("parameters", "steps", "tokens_per_s", "wall_s", "final_val_loss", "data")
    return _trained(train_world_model(replace(cfg, train=train)), keys)


def _trained(out: Path, keys: tuple[str, ...]) -> Path:
    manifest = json.loads((out / "manifest.json").read_text())
    print(json.dumps({k: manifest[k] for k in keys}, indent=2))
    print(f"wrote {out}/: model.safetensors, tokenizer.json, manifest.json and its plots")
    return out


def add_train(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "train", "train the language-model planner: supervised first, then the equilibrium rounds (planner)",
                   "embodied train supervised --out runs/train/supervised",
                   "embodied train planner --init runs/train/supervised --out runs/train/equilibrium",
                   "embodied train all",
                   "embodied train supervised --model my-hf-model --lora-r 8 --max-examples 2000 --out runs/train/lora",
                   "embodied train planner --model my-hf-model --init runs/train/lora --rounds 2 --tasks-per-round 64",
                   "embodied train world-model --model my-hf-model --lora-r 8 --max-examples 4000")  # fmt: skip
    p.add_argument(
        "stage",
        choices=("supervised", "planner", "world-model", "all"),
        help="all: the three default checkpoints in order (supervised, planner, world-model)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="checkpoint folder (default: runs/train[/virtualhome]/STAGE; all: assets/checkpoints, or runs/train/virtualhome)",
    )
    p.add_argument(
        "--epochs", type=float, default=None, help="supervised, world-model: passes over the training examples (default: the config's)"
    )
    p.add_argument(
        "--init",
        default=None,
        help="planner: the supervised checkpoint the rounds start from (runs/train[/virtualhome]/supervised); supervised: a checkpoint "
        "to go on training one epoch, expert plans in id order (the committed planner's second stage); world-model: a world-model "
        "checkpoint to go on training one epoch",
    )
    p.add_argument("--rounds", type=int, default=None, help="planner: equilibrium training rounds (default: the config's)")
    p.add_argument("--tasks-per-round", type=int, default=None, help="planner: training tasks solved a round (default: the config's)")
    p.add_argument("--curriculum", type=int, default=0,
                   help="curriculum drafts per training house (embodied/tasks/curriculum.py; about half are kept); "
                        "default 0, as the committed checkpoints")  # fmt: skip
    p.add_argument("--subwords", type=int, default=0,
                   help="supervised from scratch: WordPiece pieces in the tokenizer beyond its words (default 0: word level, "
                        "as the committed checkpoints)")  # fmt: skip
    p.add_argument("--state-variants", type=int, default=None,
                   help="world-model: draws of flipped start states per training task, as the planner's data has one "
                        "(default 0, as the committed world model)")  # fmt: skip
    p.add_argument("--pairs", default=None, help="world-model: the (plan, feedback) pairs of a planner's rounds (world_model_pairs.jsonl)")
    p.add_argument("--pairs-from", default=None,
                   help="world-model: a planner checkpoint; its equilibria on 1,024 training tasks, labelled by the executor, are "
                        "trained on too")  # fmt: skip
    p.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where the model trains")
    p.add_argument("--seed", type=int, default=0, help="the training seed (same seed, same weights)")
    p.add_argument(
        "--suite",
        choices=SUITES,
        default=Suite.PROCEDURAL.value,
        help="procedural: the training houses and templates (default); virtualhome: the train split of the VirtualHome suite "
        f"(in --dataset, default {VIRTUALHOME_SUITE}, built there when missing); outputs default to runs/train/virtualhome/STAGE",
    )
    p.add_argument("--dataset", default=None, help="--suite virtualhome: the suite folder")
    p.add_argument("--data", default=None, help=DATA_HELP)
    g = p.add_argument_group("LoRA on any Hugging Face model (supervised, planner: the equilibrium rounds, world-model)")
    g.add_argument("--model", default=None, help="a local Hugging Face causal LM folder to fine-tune with LoRA adapters; "
                   "planner: --init is the supervised adapter (without one, new adapters)")  # fmt: skip
    g.add_argument("--lora-r", type=int, default=8, help="the adapters' rank")
    g.add_argument("--qlora", action="store_true", help="the base model in 4 bits (bitsandbytes; --device cuda)")
    g.add_argument("--max-examples", type=int, default=None,
                   help="supervised, world-model: a seeded draw of N training examples (default: all)")  # fmt: skip

    p.set_defaults(func=cmd_train)
