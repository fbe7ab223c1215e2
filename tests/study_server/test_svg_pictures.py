"""The server's SVG pictures without inline style: the same picture, pixel for pixel, that
the pages' Content-Security-Policy allows opened on its own."""

from __future__ import annotations

import base64
import hashlib
import io
import xml.etree.ElementTree as ElementTree

import matplotlib.pyplot as plt
import pytest

from study_server.routes.security import CONTENT_SECURITY_POLICY
from study_server.routes.svg_pictures import svg_response, without_inline_style


def figure_svg() -> str:
    """A matplotlib figure with what the report's figures draw: lines, dashes, bars, error
    bars, markers, text and a legend."""
    figure, ax = plt.subplots(figsize=(4, 3))
    ax.bar(["Quixote", "baseline", "both"], [0.5, 0.3, 0.2], color=["#1d4f91", "#aaa", "#ddd"])
    ax.errorbar([0, 1, 2], [0.5, 0.3, 0.2], yerr=[0.1, 0.05, 0.02], fmt="o", capsize=4)
    ax.axhline(1 / 3, linestyle="--", color="k", label="uniform")
    ax.plot([0, 2], [0.1, 0.4], linewidth=3, solid_joinstyle="miter", label="a line")
    ax.set_title("Shares & <answers>")
    ax.legend()
    buffer = io.StringIO()
    figure.savefig(buffer, format="svg")
    plt.close(figure)
    return buffer.getvalue()


def test_style_attributes_and_the_universal_rule_become_attributes():
    original = figure_svg()
    assert 'style="' in original and "<style" in original  # what matplotlib writes
    text, kept = without_inline_style(original)
    assert kept == []
    assert 'style="' not in text and "<style" not in text
    root = ElementTree.fromstring(text.encode())  # still well-formed XML
    assert root.get("stroke-linejoin") == "round" and root.get("stroke-linecap") == "butt"
    assert any(e.get("stroke-linejoin") == "miter" for e in root.iter())  # the element's own


def test_a_style_outranks_the_elements_own_attribute():
    text, _ = without_inline_style(
        '<svg xmlns="http://www.w3.org/2000/svg"><rect fill="red" width="2" '
        'style="fill: #00f; font-family: &quot;DejaVu Sans&quot;"/></svg>')
    assert text == ('<svg xmlns="http://www.w3.org/2000/svg"><rect fill="#00f" width="2" '
                    'font-family="&quot;DejaVu Sans&quot;"/></svg>')


def test_what_cannot_be_read_is_refused_by_name():
    with pytest.raises(ValueError, match="cannot read 'fill'"):
        without_inline_style('<svg><rect style="fill"/></svg>')
    with pytest.raises(ValueError, match="expected attributes in double quotes"):
        without_inline_style("<svg><rect x='1' style='fill: red'/></svg>")


def test_another_style_element_is_allowed_by_its_hash_only():
    rule = "rect { fill: #00f }"
    response = svg_response(f'<svg xmlns="http://www.w3.org/2000/svg"><style>{rule}</style>'
                            '<rect width="2" style="stroke: red"/></svg>')
    digest = base64.b64encode(hashlib.sha256(rule.encode()).digest()).decode()
    policy = response.headers["Content-Security-Policy"]
    assert f"style-src 'self' 'sha256-{digest}';" in policy
    assert "unsafe" not in policy
    assert policy.replace(f" 'sha256-{digest}'", "") == CONTENT_SECURITY_POLICY
    assert 'stroke="red"' in response.get_data(as_text=True)
    plain = svg_response('<svg xmlns="http://www.w3.org/2000/svg"/>')
    assert "Content-Security-Policy" not in plain.headers  # the server's own is added later


@pytest.mark.browser
def test_the_picture_is_the_same_pixel_for_pixel_in_chromium(browser):
    original = figure_svg()
    converted, _ = without_inline_style(original)
    page = browser.new_page(viewport={"width": 420, "height": 320})
    shots = []
    for text in (original, converted):
        page.goto("data:image/svg+xml;base64," + base64.b64encode(text.encode()).decode())
        shots.append(page.screenshot())
    page.close()
    assert shots[0] == shots[1]
