"""A domain tokenizer (Hugging Face `tokenizers`, WordPiece) for the planner's text.

Words are lower-cased and split from punctuation; `<`, `>`, `(`, `)` and newlines are tokens of
their own, so a script line costs a handful of tokens (`[walk] < fridge > ( 30 )`) and the object
name in a plan is the same token as in the scene lines. Every integer below `NUMBER_TOKENS` is
one token, so any id a scene can have is written as one token (the decoder's scene constraint
works on single tokens); a larger number is written digit by digit as `#d` tokens, so any id at all
can still be written.

Every word of the fixed vocabulary (verbs, states, catalog classes, numbers) and of the training
text is one token. Trained with `subwords=N`, any other word is spelled in WordPiece pieces
(`wash ##ing`), the training text's N most frequent ones, down to single characters, so no ASCII
word is lost (`unk_rate` measures it); with `subwords=0` (the committed checkpoints) it is word
level and an unseen word becomes `[unk]`. Accents are stripped first. `decode_lines` turns
generated tokens back into script text with VirtualHome's spacing.
"""

from __future__ import annotations

import re
from collections import Counter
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


_ALPHABET = [chr(c) for c in range(33, 127)]  # printable ASCII: every piece a word can be spelled in
PIECE = "##"  # WordPiece's prefix of a piece that continues a word


def _frequent_pieces(splitter: Tokenizer, texts: list[str], n: int) -> list[str]:
    """The `n` most frequent pieces of 2 to 4 characters of the words of `texts` (a word's start as
    itself, an inner piece as `##piece`), ties in alphabetical order. Counted here rather than by
    `tokenizers`' WordPiece trainer, which breaks ties in hash order: the same text gave two
    vocabularies, and the same seed must give the same model."""
    counts: Counter = Counter()
    for text in texts:
        normal = splitter.normalizer.normalize_str(text)
        for word, _ in splitter.pre_tokenizer.pre_tokenize_str(normal):
            counts.update(word[:k] for k in range(2, 5) if len(word) > k)
            counts.update(PIECE + word[i : i + k] for k in range(2, 5) for i in range(1, len(word) - k + 1))
    return [piece for piece, _ in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))[:n]]


def _build(vocab: dict[str, int], pieces: bool = False) -> Tokenizer:
    tok = Tokenizer(models.WordPiece(vocab, unk_token=UNK, continuing_subword_prefix=PIECE) if pieces else
                    models.WordLevel(vocab, unk_token=UNK))  # fmt: skip
    tok.normalizer = normalizers.Sequence([normalizers.NFKD(), normalizers.StripAccents(), normalizers.Lowercase()])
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
    def train(cls, texts: Iterable[str], min_frequency: int = 2, subwords: int = 0) -> PlanTokenizer:
        """A tokenizer whose vocabulary is the fixed tokens (verbs, states, catalog classes, numbers)
        plus the words of `texts` seen at least `min_frequency` times (titles, descriptions, feedback),
        plus the `subwords` most frequent pieces of their words and every ASCII character as a word
        start and a piece (0: word level, no pieces)."""
        texts = [_spell_long_numbers(t) for t in texts]
        counter = _build({UNK: 0})
        trainer = trainers.WordLevelTrainer(vocab_size=100_000, min_frequency=min_frequency, special_tokens=list(SPECIAL))
        counter.train_from_iterator(texts, trainer=trainer)
        learned = sorted(counter.get_vocab(), key=counter.get_vocab().get)
        words = [*SPECIAL, *_fixed_vocabulary(), *learned]
        if subwords:
            words += [*_ALPHABET, *(PIECE + c for c in _ALPHABET), *_frequent_pieces(counter, texts, subwords)]
        words = list(dict.fromkeys(words))  # fixed ids first, in a stable order
        return cls(_build({w: i for i, w in enumerate(words)}, pieces=bool(subwords)))

    @property
    def vocab_size(self) -> int:
        return self.tok.get_vocab_size()

    def encode(self, text: str) -> list[int]:
        return self.tok.encode(_spell_long_numbers(text), add_special_tokens=False).ids

    def tokens(self, text: str) -> list[str]:
        return self.tok.encode(_spell_long_numbers(text), add_special_tokens=False).tokens

    def unk_rate(self, texts: Iterable[str]) -> float:
        """The share of tokens of `texts` that are `[unk]` (0 when nothing is lost)."""
        ids = [i for t in texts for i in self.encode(t)]
        return sum(i == self.unk_id for i in ids) / len(ids) if ids else 0.0

    def id_of(self, token: str) -> int | None:
        return self.tok.token_to_id(token)

    def prefix_ids(self, text: str) -> list[int]:
        """A prompt's tokens: [bos], then the text."""
        return [self.bos_id, *self.encode(text)]

    def ended(self, ids: list[int]) -> bool:
        """Whether decoding may stop: END or [eos] was just written."""
        return bool(ids) and ids[-1] in (self.end_id, self.eos_id)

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
    and the `##` pieces of a word joined, verbs upper case."""
    out, previous = "", ""
    for w in words:
        if w.startswith(PIECE):  # a WordPiece piece continues the word before it
            out += w[len(PIECE) :]
        elif w.startswith("#") and previous.startswith("#") and not previous.startswith(PIECE):
            out += w[1:]
        else:
            text = w[1:] if w.startswith("#") else w.upper() if w.startswith("[") and w.endswith("]") else w
            glue = not out or out.endswith(("<", "(")) or text in (">", ")", ".", ",", ":", ";")
            out += text if glue else " " + text
        previous = w
    return out
