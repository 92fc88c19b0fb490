"""A domain tokenizer (Hugging Face `tokenizers`, word level) for the planner's text.

Words are lower-cased and split from punctuation; `<`, `>`, `(`, `)` and newlines are tokens of
their own, so a script line costs a handful of tokens (`[walk] < fridge > ( 30 )`) and the object
name in a plan is the same token as in the scene lines. Every integer below `NUMBER_TOKENS` is
one token, so any id a scene can have is written as one token (the decoder's scene constraint
works on single tokens); a larger number is written digit by digit as `#d` tokens, so any id at all
can still be written. A word the training text never had becomes `[unk]`, never an error.
`decode_lines` turns generated tokens back into script text with VirtualHome's spacing.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from tokenizers import Regex, Tokenizer, models, normalizers, pre_tokenizers, trainers

from embodied.scene.catalog import FIXTURE_CLASSES, PROP_CLASSES
from planner.lm.text import END, NULL
from skills.verbs import VERBS

NUMBER_TOKENS = 1024  # integers 0..1023 are single tokens
PAD, UNK, BOS, EOS = "[pad]", "[unk]", "[bos]", "[eos]"
SPECIAL = (PAD, UNK, BOS, EOS)
NEWLINE = "\n"
_STATES = ("open", "closed", "on", "off", "clean", "dirty")


def _spell_long_numbers(text: str) -> str:
    """`12345` -> `#1 #2 #3 #4 #5` for numbers that have no token of their own."""
    return re.sub(r"\d+", lambda m: m.group(0) if int(m.group(0)) < NUMBER_TOKENS else " ".join(f"#{d}" for d in m.group(0)), text)


def _fixed_vocabulary() -> list[str]:
    """Tokens every tokenizer has, whatever it was trained on: verbs, states, catalog classes, numbers."""
    words = [f"[{v.lower()}]" for v in VERBS] + [f"[{s}]" for s in _STATES]
    words += sorted({c.lower() for c in [*FIXTURE_CLASSES, *PROP_CLASSES]}) + ["floor", "door", "on", "in", END.lower(), NULL.lower()]
    words += ["<", ">", "(", ")", NEWLINE, ".", ",", ":", ";"]
    words += [str(i) for i in range(NUMBER_TOKENS)] + [f"#{d}" for d in range(10)]
    return words


def _build(vocab: dict[str, int]) -> Tokenizer:
    tok = Tokenizer(models.WordLevel(vocab, unk_token=UNK))
    tok.normalizer = normalizers.Lowercase()
    tok.pre_tokenizer = pre_tokenizers.Sequence(
        [
            pre_tokenizers.Split(Regex(r"\n"), behavior="isolated"),
            pre_tokenizers.Split(Regex(r"[ \t]+"), behavior="removed"),
            pre_tokenizers.Split(Regex(r"[<>()]|[.,:;!?](?=\s|$)"), behavior="isolated"),  # not the dot of (1.1002)
        ]
    )
    return tok


class PlanTokenizer:
    """Encode prompts and plans to ids, decode generated ids to script lines."""

    def __init__(self, tokenizer: Tokenizer):
        self.tok = tokenizer
        self.pad_id, self.unk_id, self.bos_id, self.eos_id = (tokenizer.token_to_id(t) for t in SPECIAL)
        self.newline_id = tokenizer.token_to_id(NEWLINE)
        self.end_id = tokenizer.token_to_id(END.lower())

    @classmethod
    def train(cls, texts: Iterable[str], min_frequency: int = 2) -> PlanTokenizer:
        """A tokenizer whose vocabulary is the fixed tokens (verbs, states, catalog classes, numbers)
        plus the words of `texts` seen at least `min_frequency` times (titles, descriptions, feedback)."""
        counter = _build({UNK: 0})
        trainer = trainers.WordLevelTrainer(vocab_size=100_000, min_frequency=min_frequency, special_tokens=list(SPECIAL))
        counter.train_from_iterator((_spell_long_numbers(t) for t in texts), trainer=trainer)
        learned = sorted(counter.get_vocab(), key=counter.get_vocab().get)
        words = list(dict.fromkeys([*SPECIAL, *_fixed_vocabulary(), *learned]))  # fixed ids first, in a stable order
        return cls(_build({w: i for i, w in enumerate(words)}))

    @property
    def vocab_size(self) -> int:
        return self.tok.get_vocab_size()

    def encode(self, text: str) -> list[int]:
        return self.tok.encode(_spell_long_numbers(text), add_special_tokens=False).ids

    def tokens(self, text: str) -> list[str]:
        return self.tok.encode(_spell_long_numbers(text), add_special_tokens=False).tokens

    def id_of(self, token: str) -> int | None:
        return self.tok.token_to_id(token)

    def decode_lines(self, ids: Iterable[int]) -> tuple[list[str], bool]:
        """(script lines, ended): the text up to END or [eos] as lines with VirtualHome spacing
        (`[WALK] <fridge> (30)`), and whether END was written."""
        lines, words, ended = [], [], False
        for i in ids:
            if i in (self.end_id, self.eos_id):
                ended = True
                break
            if i == self.newline_id:
                lines.append(_join(words))
                words = []
            else:
                words.append(self.tok.id_to_token(i))
        if words:
            lines.append(_join(words))
        return [line for line in lines if line], ended

    def save(self, folder: Path) -> None:
        Path(folder).mkdir(parents=True, exist_ok=True)
        self.tok.save(str(Path(folder) / "tokenizer.json"))

    @classmethod
    def load(cls, folder: Path) -> PlanTokenizer:
        path = Path(folder) / "tokenizer.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path} does not exist; a checkpoint folder holds tokenizer.json (`embodied train ...` writes it)")
        return cls(Tokenizer.from_file(str(path)))


def _join(words: list[str]) -> str:
    """Tokens of one line -> text: no space inside `< >` and `( )`, the `#d` digits of a long number
    joined, verbs upper case."""
    out, previous = "", ""
    for w in words:
        if w.startswith("#") and previous.startswith("#"):
            out += w[1:]
        else:
            text = w[1:] if w.startswith("#") else w.upper() if w.startswith("[") and w.endswith("]") else w
            glue = not out or out.endswith(("<", "(")) or text in (">", ")", ".", ",", ":", ";")
            out += text if glue else " " + text
        previous = w
    return out
