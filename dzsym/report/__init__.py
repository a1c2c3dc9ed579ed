"""Derivation records and reports: terminal text, LaTeX/Markdown, JSON, HTML."""
