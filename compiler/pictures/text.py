"""Text from a spec, a URDF or a plan, made safe for the renderers that read markup.

Everything a spec, a URDF or a plan carries is text: names, notes, reasons, file names. The
pictures hand it to renderers that would read it as markup: viser's markdown panels render
markdown and raw HTML unsanitised (an `<iframe srcdoc>` in a task name ran script with the
view's origin), and plotly reads a subset of HTML in every string it draws (`<a href>`, `<span
style>`: a task name became a live link). So every such string goes through one of these
functions on its way there, and only the text we write ourselves stays markup.

A viser panel is written as one HTML block (`panel`): markdown hands an HTML block to the
browser's HTML parser as it is, so the names in it, HTML-escaped, are text. Escaping them as
markdown instead is not enough: remark-gfm turns every `https://...`, `www.` and `a@b.c` of a
text into a link after the escapes are read. The report's own HTML escapes with `html.escape`;
viser's 3D labels, dropdowns and checkboxes draw plain text and need nothing.
"""

from __future__ import annotations

import html
import unicodedata

_BIDI = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
"""Bidirectional overrides: they reorder the text around them, so a name could read as
another (they are shown as U+FFFD)."""


def _plain(text: object) -> str:
    """One line of visible characters: a control character is a space (a newline would start
    a new markdown block), a bidirectional override the replacement character."""
    out = []
    for char in str(text):
        if char in _BIDI:
            out.append("\ufffd")
        elif unicodedata.category(char) == "Cc":
            out.append(" ")
        else:
            out.append(char)
    return "".join(out)


def html_text(text: object) -> str:
    """`text` as literal text inside a viser panel's HTML (`panel`): one line, `&`, `<`, `>`
    and both quotes as entities."""
    return html.escape(_plain(text), quote=True)


def panel(inner: str) -> str:
    """A viser markdown panel's content as one HTML block (CommonMark's kind 6, which a blank
    line would end: there is none, the block is one line), so markdown never reads what is
    inside: `inner` is our HTML with every text from a file through `html_text`."""
    return "<div>" + " ".join(inner.splitlines()) + "</div>"


def plotly(text: object) -> str:
    """`text` as literal text in a plotly string (a trace's text, names, categories, hover
    data, axis labels): plotly splits a string on its tags and then decodes the entities of the
    text between them, so `&`, `<` and `>` written as entities show as themselves."""
    return html.escape(str(text), quote=False)

