"""MkDocs hook: the docstrings are numpydoc with Sphinx roles; show the roles' targets as plain code.

``:func:`solve``` renders as ``:func:<code>solve</code>``: the role is dropped (``~a.b.C`` shows ``C``),
and a ``.. math::`` directive becomes the code block of its LaTeX source. No link is made, so nothing
here can break the strict build.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:func|class|mod|data|attr|meth|exc|obj|math):<code>(~?)([^<]*)</code>")
_MATH_ALONE = re.compile(r"<p>\.\. math::</p>\s*")
_MATH_INLINE = re.compile(r"<p>\.\. math:: (.*?)</p>", re.S)


def _role(m: re.Match) -> str:
    target = m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2)
    return f"<code>{target}</code>"


def on_page_content(html: str, **kwargs) -> str:
    html = _ROLE.sub(_role, html)
    html = _MATH_ALONE.sub("", html)
    return _MATH_INLINE.sub(r'<div class="highlight"><pre><code>\1</code></pre></div>', html)
