"""A BERT encoder's forward pass in plain torch, from the model's own files.

all-MiniLM-L6-v2 is a BERT model: embeddings, then six layers of self-attention and a
feed-forward block, each closed by a residual sum and a layer norm. :class:`BertEncoder`
runs exactly the operations of transformers' ``BertModel`` (its SDPA attention, in its
order, with its boolean padding mask, or none when nothing is padded) on the weights of
``model.safetensors``, and tokenizes with the model's ``tokenizer.json`` through the
tokenizers library, as ``BertTokenizerFast`` does: a test checks that both give the same
token ids and the same hidden states, bit for bit. Importing transformers took 3-4 s of a
command's start; torch alone takes about 1.5 s.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

__all__ = ["BertEncoder"]


class BertEncoder:
    """The model in folder ``root`` (``config.json``, ``model.safetensors``,
    ``tokenizer.json``), loaded at construction, in evaluation mode (no dropout)."""

    def __init__(self, root: Path, max_tokens: int) -> None:
        # the embed extra, optional
        from safetensors.torch import load_file
        from tokenizers import Tokenizer

        self.config = json.loads((root / "config.json").read_text(encoding="utf-8"))
        if self.config.get("position_embedding_type", "absolute") != "absolute" \
                or self.config["hidden_act"] != "gelu":
            raise ValueError(f"{root}: not a BERT model this encoder runs")
        self._weights = {name.removeprefix("bert."): tensor
                         for name, tensor in load_file(str(root / "model.safetensors")).items()}
        self._tokenizer = Tokenizer.from_file(str(root / "tokenizer.json"))
        self._tokenizer.enable_truncation(max_length=max_tokens)
        self._tokenizer.enable_padding(pad_id=self.config["pad_token_id"], pad_token="[PAD]")

    def tokens(self, texts: Sequence[str]) -> dict:
        """``input_ids``, ``token_type_ids`` and ``attention_mask`` of ``texts``, padded to
        the longest and cut at ``max_tokens`` (tensors, one row per text)."""
        # the embed extra, optional
        import torch

        encodings = self._tokenizer.encode_batch(list(texts))
        return {"input_ids": torch.tensor([e.ids for e in encodings]),
                "token_type_ids": torch.tensor([e.type_ids for e in encodings]),
                "attention_mask": torch.tensor([e.attention_mask for e in encodings])}

    def hidden_states(self, tokens: dict, padded: bool = True):
        """The last layer's token vectors (batch x tokens x hidden size). ``padded`` False:
        the layers that read one token at a time (the linear maps, their norms) run on the
        texts' own tokens only, and the padding's vectors come back as zeros; a text's own
        tokens get the same vectors (attention never reads the padding, and a row of a matrix
        product does not depend on the other rows: a test checks it), for a third less work
        on batches of unequal texts."""
        # the embed extra, optional
        import torch
        from torch.nn import functional

        config, weights = self.config, self._weights
        size = config["hidden_size"]
        head = size // config["num_attention_heads"]
        ids, mask = tokens["input_ids"], tokens["attention_mask"]
        batch, length = ids.shape

        def linear(x, name):
            return functional.linear(x, weights[f"{name}.weight"], weights[f"{name}.bias"])

        def norm(x, name):
            return functional.layer_norm(x, (size,), weights[f"{name}.weight"],
                                         weights[f"{name}.bias"], config["layer_norm_eps"])

        x = (functional.embedding(ids, weights["embeddings.word_embeddings.weight"],
                                  padding_idx=config["pad_token_id"])
             + functional.embedding(tokens["token_type_ids"],
                                    weights["embeddings.token_type_embeddings.weight"]))
        x = x + functional.embedding(torch.arange(length)[None, :],
                                     weights["embeddings.position_embeddings.weight"])
        x = norm(x, "embeddings.LayerNorm")
        attend = (None if mask.all() else  # as transformers: no mask when nothing is padded
                  mask.bool()[:, None, None, :].expand(batch, 1, length, length).contiguous())
        own = None if padded or attend is None else mask.bool().reshape(-1)
        if own is not None:  # the texts' own tokens, one row each
            x = x.reshape(batch * length, size)[own]

        def batched(rows):
            """Rows of the own tokens (or batch x tokens already) as batch x tokens x width,
            the padding zeros."""
            if own is None:
                return rows
            out = rows.new_zeros(batch * length, rows.shape[-1])
            out[own] = rows
            return out.view(batch, length, -1)

        for layer in range(config["num_hidden_layers"]):
            at = f"encoder.layer.{layer}"
            q, k, v = (batched(linear(x, f"{at}.attention.self.{part}"))
                       .view(batch, length, -1, head).transpose(1, 2)
                       for part in ("query", "key", "value"))
            attended = functional.scaled_dot_product_attention(
                q, k, v, attn_mask=attend, dropout_p=0.0, scale=head ** -0.5, is_causal=False)
            attended = attended.transpose(1, 2).contiguous().reshape(batch, length, -1)
            if own is not None:
                attended = attended.reshape(batch * length, -1)[own]
            x = norm(linear(attended, f"{at}.attention.output.dense") + x,
                     f"{at}.attention.output.LayerNorm")
            inner = functional.gelu(linear(x, f"{at}.intermediate.dense"))
            x = norm(linear(inner, f"{at}.output.dense") + x, f"{at}.output.LayerNorm")
        return batched(x)
