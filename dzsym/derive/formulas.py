"""Formulas for the reports: presentation MathML (HTML, rendered natively by browsers) and LaTeX.

:class:`FormulaPrinter` subclasses sympy's :class:`~sympy.printing.mathml.MathMLPresentationPrinter`
and :class:`LatexFormulaPrinter` sympy's :class:`~sympy.printing.latex.LatexPrinter`; each override
names what it customises. :func:`formula_mathml` returns a complete ``<math>`` element whose text
is escaped for HTML (sympy's printer writes the ``<`` of a relation unescaped).
"""

from __future__ import annotations

import html

import sympy as sp
from sympy.printing.conventions import split_super_sub
from sympy.printing.latex import LatexPrinter
from sympy.printing.mathml import MathMLPresentationPrinter

__all__ = ["MODIFIERS", "FormulaPrinter", "LatexFormulaPrinter", "formula_latex", "formula_mathml"]

#: Name suffixes drawn as accents over the symbol, as sympy's LaTeX printer does (``Psihat_1`` is a
#: hatted Psi with subscript 1): suffix -> the accent character.
MODIFIERS = {"hat": "^", "tilde": "~", "ddot": "\u00a8", "dot": "\u02d9", "bar": "\u00af"}


class FormulaPrinter(MathMLPresentationPrinter):
    """sympy's presentation MathML printer, with three changes for the report.

    - ``_print_Symbol``: the name suffixes of :data:`MODIFIERS` become accents (``thetahat`` is
      a hatted theta), and a subscript ``star`` becomes a superscript asterisk (``k_star`` is k*).
    - ``_print_Piecewise``: a brace and a table of cases instead of ``piecewise((e, c), ...)``.
    - ``_print_sat``: ``sat`` (dzsym's saturation) printed as an upright function name.
    """

    def _mi(self, text):
        element = self.dom.createElement("mi")
        element.appendChild(self.dom.createTextNode(text))
        return element

    def _mtext(self, text):
        element = self.dom.createElement("mtext")
        element.appendChild(self.dom.createTextNode(f"\u2003{text}\u2003"))
        return element

    def _print_Symbol(self, sym, style="plain"):
        name, supers, subs = split_super_sub(sym.name)
        accent = next((m for m in MODIFIERS if name.endswith(m) and len(name) > len(m)), None)
        if accent is None and "star" not in subs:
            return super()._print_Symbol(sym, style=style)
        if accent is not None:
            name = name[: -len(accent)]
        base = super()._print_Symbol(sp.Symbol(name), style=style)
        if accent is not None:
            over = self.dom.createElement("mover")
            over.setAttribute("accent", "true")
            mark = self.dom.createElement("mo")
            mark.appendChild(self.dom.createTextNode(MODIFIERS[accent]))
            over.appendChild(base)
            over.appendChild(mark)
            base = over
        if "star" in subs:
            subs = [s for s in subs if s != "star"]
            supers = ["*", *supers]
        if not subs and not supers:
            return base
        tag = "msubsup" if subs and supers else ("msub" if subs else "msup")
        element = self.dom.createElement(tag)
        element.appendChild(base)
        if subs:
            element.appendChild(self._mi(" ".join(subs)))
        if supers:
            element.appendChild(self._mi(" ".join(supers)))
        return element

    def _print_Piecewise(self, expr):
        row = self.dom.createElement("mrow")
        brace = self.dom.createElement("mo")
        brace.appendChild(self.dom.createTextNode("{"))
        row.appendChild(brace)
        table = self.dom.createElement("mtable")
        table.setAttribute("columnalign", "left")
        for value, condition in expr.args:
            line = self.dom.createElement("mtr")
            if condition == sp.true:
                cells = [self._print(value), self._mtext("otherwise")]
            else:
                cells = [self._print(value), self._mtext("if"), self._print(condition)]
            for part in cells:
                cell = self.dom.createElement("mtd")
                cell.appendChild(part)
                line.appendChild(cell)
            table.appendChild(line)
        row.appendChild(table)
        return row

    def _print_sat(self, expr):
        row = self.dom.createElement("mrow")
        row.appendChild(self._mi("sat"))
        fenced = self.dom.createElement("mrow")
        for text, node in (("(", None), (None, expr.args[0]), (")", None)):
            if node is None:
                mark = self.dom.createElement("mo")
                mark.appendChild(self.dom.createTextNode(text))
                fenced.appendChild(mark)
            else:
                fenced.appendChild(self._print(node))
        row.appendChild(fenced)
        return row


def _serialize(node) -> str:
    """Serialize a minidom node, unescaping sympy's entity strings and escaping all text properly."""
    if node.nodeType == node.TEXT_NODE:
        return html.escape(html.unescape(node.data), quote=False)
    attributes = "".join(f' {k}="{html.escape(v)}"' for k, v in node.attributes.items())
    children = "".join(_serialize(child) for child in node.childNodes)
    return f"<{node.tagName}{attributes}>{children}</{node.tagName}>"


def formula_mathml(expr, *, display: bool = True) -> str:
    """``expr`` as a complete MathML ``<math>`` element.

    Parameters
    ----------
    expr : sympy expression or relation
    display : bool
        Block display (``display="block"``) or inline.

    Returns
    -------
    str
        ``<math xmlns="http://www.w3.org/1998/Math/MathML" ...>...</math>``, safe to embed in HTML.

    Examples
    --------
    >>> import sympy as sp
    >>> formula_mathml(sp.Symbol("x") < 1, display=False)  # doctest: +ELLIPSIS
    '<math xmlns=...><mrow><mi>x</mi><mo>&lt;</mo><mn>1</mn></mrow></math>'
    """
    printer = FormulaPrinter()
    body = _serialize(printer._print(sp.sympify(expr)))
    mode = "block" if display else "inline"
    return f'<math xmlns="http://www.w3.org/1998/Math/MathML" display="{mode}">{body}</math>'


class LatexFormulaPrinter(LatexPrinter):
    """sympy's LaTeX printer, printing ``sat`` itself.

    ``printmethod`` is renamed so that :meth:`_print_sat` is used instead of ``sat._latex``, which
    does not accept the ``exp`` keyword sympy passes for a power (``sat(s/eps)**2`` raised a
    ``TypeError``).
    """

    printmethod = "_dzsym_latex"

    def _print_sat(self, expr, exp=None):
        tex = rf"\operatorname{{sat}}\left({self._print(expr.args[0])}\right)"
        return tex if exp is None else f"{tex}^{{{exp}}}"


def formula_latex(expr) -> str:
    r"""``expr`` as LaTeX (as :func:`sympy.latex`, with ``sat`` printed by :class:`LatexFormulaPrinter`).

    Examples
    --------
    >>> import sympy as sp
    >>> from dzsym.model.filtered_error import sat
    >>> print(formula_latex(sat(sp.Symbol("s"))**2))
    \operatorname{sat}\left(s\right)^{2}
    """
    return LatexFormulaPrinter().doprint(sp.sympify(expr))
