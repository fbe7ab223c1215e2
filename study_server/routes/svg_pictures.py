"""The server's SVG pictures (the live report's figures, the workbench's plot graph) without
inline style, so that the pages' Content-Security-Policy allows them opened on their own.

Matplotlib writes each element's paint as a ``style="fill: #fff; stroke-width: 0.8"``
attribute and adds ``<style>*{stroke-linejoin: round; stroke-linecap: butt}</style>``; the
policy (``style-src 'self'``) refuses both once the picture is a document of its own (an
``<img>`` does not apply it). Every such property is also an SVG presentation attribute,
so each ``style`` attribute becomes attributes of the same element, and the universal rule
becomes attributes of the root ``<svg>``, which every element inherits (both properties are
inherited ones). A style attribute outranks a presentation attribute the element already
has, so its value replaces that attribute. Any other ``<style>`` element is left as it is
and allowed by its hash in the picture's own policy.
"""

from __future__ import annotations

import base64
import hashlib
import html
import re

from flask import Response

from study_server.routes.security import CONTENT_SECURITY_POLICY

__all__ = ["svg_response", "without_inline_style"]

_TAG = re.compile(r"<([A-Za-z][\w:.-]*)(\s[^<>]*?)?(/?)>")
_ATTRIBUTE = re.compile(r'([\w:.-]+)\s*=\s*"([^"]*)"')
_ATTRIBUTES = re.compile(r'(?:\s+[\w:.-]+\s*=\s*"[^"]*")*\s*')
_STYLE_ELEMENT = re.compile(r"<style\b[^>]*>(.*?)</style>\s*", re.S)
_UNIVERSAL_RULE = re.compile(r"\s*\*\s*\{([^{}]*)\}\s*")
_STYLE_ATTRIBUTE = re.compile(r"\sstyle\s*=")
_PROPERTY = re.compile(r"^[a-z-]+$")


def _declarations(text: str) -> dict[str, str]:
    """``"fill: #fff; stroke: none"`` -> ``{"fill": "#fff", "stroke": "none"}``."""
    found = {}
    for part in html.unescape(text).split(";"):
        name, colon, value = part.partition(":")
        name, value = name.strip().lower(), value.strip()
        if not colon or not _PROPERTY.match(name) or not value:
            raise ValueError(f"SVG style {text!r}: cannot read {part.strip()!r}; expected "
                             "'property: value' declarations")
        found[name] = value
    return found


def _start_tag(tag: re.Match, inherited: dict[str, str]) -> str:
    """The start tag ``tag`` with its ``style`` attribute as attributes (they replace the
    tag's own: a style outranks a presentation attribute), after ``inherited`` ones (which
    the tag's own replace)."""
    name, rest, closing = tag.group(1), tag.group(2) or "", tag.group(3)
    if not _ATTRIBUTES.fullmatch(rest):
        raise ValueError(f"SVG tag {tag.group(0)[:80]!r}: expected attributes in double quotes")
    own = dict(_ATTRIBUTE.findall(rest))
    styled = _declarations(own.pop("style")) if "style" in own else {}
    attributes = {**{key: html.escape(value) for key, value in inherited.items()}, **own,
                  **{key: html.escape(value) for key, value in styled.items()}}
    text = "".join(f' {key}="{value}"' for key, value in attributes.items())
    return f"<{name}{text}{closing}>"


def without_inline_style(svg: str) -> tuple[str, list[str]]:
    """``svg`` with its style attributes and universal rule as presentation attributes;
    the contents of the ``<style>`` elements left (to allow by hash)."""
    inherited: dict[str, str] = {}
    kept: list[str] = []

    def style_element(found: re.Match) -> str:
        rule = _UNIVERSAL_RULE.fullmatch(found.group(1))
        if rule is None:
            kept.append(found.group(1))
            return found.group(0)
        inherited.update(_declarations(rule.group(1).strip().rstrip(";")))
        return ""

    svg = _STYLE_ELEMENT.sub(style_element, svg)
    roots = []

    def tag(found: re.Match) -> str:
        if found.group(1) == "svg" and not roots:
            roots.append(found)
            return _start_tag(found, inherited)
        if not _STYLE_ATTRIBUTE.search(found.group(2) or ""):
            return found.group(0)
        return _start_tag(found, {})

    return _TAG.sub(tag, svg), kept


def _hash(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode()).digest()).decode() + "'"


def svg_response(svg: str) -> Response:
    """``svg`` served as a picture the pages' policy allows, alone as in a page."""
    text, kept = without_inline_style(svg)
    response = Response(text, mimetype="image/svg+xml")
    if kept:
        response.headers["Content-Security-Policy"] = CONTENT_SECURITY_POLICY.replace(
            "style-src 'self'", " ".join(["style-src 'self'", *map(_hash, kept)]))
    return response
