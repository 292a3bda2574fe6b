"""Where the docs and example scenes that ship with blastfsi are (``blastfsi docs``).

A pip install puts them inside the package (``blastfsi/docs``, ``blastfsi/examples``: see
``setup.py``); an editable install or a source checkout has them at the top of the tree.
"""

from __future__ import annotations

from pathlib import Path

from .errors import SceneError, did_you_mean


def shipped(folder: str) -> Path:
    """The installed ``docs`` or ``examples`` folder."""
    import blastfsi

    here = Path(blastfsi.__file__).resolve().parent
    for candidate in (here / folder, here.parent / folder):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"blastfsi's {folder}/ is not installed beside {here}")


def doc_pages() -> dict[str, Path]:
    """{page name: path}, e.g. ``study`` or ``verification/fluid``."""
    root = shipped("docs")
    return {str(p.relative_to(root).with_suffix("")): p for p in sorted(root.rglob("*.md"))}


def doc_page(name: str) -> Path:
    pages = doc_pages()
    key = name.removesuffix(".md").removeprefix("docs/")
    if key not in pages:
        raise SceneError("page", "no such documentation page", value=name,
                         hint=did_you_mean(key, pages))
    return pages[key]
