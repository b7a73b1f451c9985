"""Griffe extension for the docs site (mkdocs.yml): Sphinx roles in docstrings become links.

tdcr's docstrings cross-reference with Sphinx roles (``:func:`plot_robot```,
``:class:`~tdcr.Sphere```, ``:meth:`tdcr.Robot.disk_frames```, ``:mod:`tdcr.mujoco```), which
read well in ``help()`` and in an editor. mkdocstrings links with Markdown references
(``[plot_robot][tdcr.plot.plot_robot]``), so this extension rewrites each role when griffe loads
the package: a name is looked up in the documenting object's class, then in its module and the
modules above it, then as a full path; ``~`` shows only the last component. A name found
nowhere stays inline code: another library's (``:mod:`mujoco```) quietly, a ``tdcr.…`` name or
a bare one with a warning, which fails ``mkdocs build --strict``, so that a misspelt reference
does not go unnoticed.
"""

from __future__ import annotations

import logging
import re
from typing import Any, Optional

import griffe

ROLE = re.compile(r":(?:func|class|meth|mod|attr|data|exc|obj):`(~?)([\w.]+)(?:\(\))?`")
EXTERNAL = ("mujoco", "numpy", "matplotlib", "dask", "concurrent")
LOG = logging.getLogger("mkdocs.plugins.tdcr_roles")


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx cross-reference roles as mkdocstrings/autorefs Markdown links."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        self._collection = loader.modules_collection
        self._walk(pkg, set())

    def _walk(self, obj: Any, seen: set) -> None:
        if obj.path in seen or obj.is_alias:
            return
        seen.add(obj.path)
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(lambda m: self._link(m, obj), obj.docstring.value)
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(member, seen)

    def _exists(self, path: str) -> bool:
        """Whether ``path`` names an object, following re-exports and inherited members."""
        first, *rest = path.split(".")
        try:
            obj: Any = self._collection[first]
            for part in rest:
                if obj.is_alias:
                    obj = obj.final_target
                members = obj.all_members if obj.is_class else obj.members
                obj = members[part]
        except (KeyError, ValueError, AttributeError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            return False
        return True

    def _resolve(self, name: str, obj: Any) -> Optional[str]:
        scopes = []
        scope = obj if obj.is_class or obj.is_module else obj.parent
        while scope is not None:
            scopes.append(scope.path)
            scope = scope.parent
        for base in scopes:
            if self._exists(f"{base}.{name}"):
                return f"{base}.{name}"
        if self._exists(name):
            return name
        return None

    def _link(self, m: re.Match, obj: Any) -> str:
        short, name = m.group(1) == "~", m.group(2)
        text = name.rsplit(".", 1)[-1] if short else name
        target = self._resolve(name, obj)
        if target is None:
            external = name.split(".")[0] in EXTERNAL
            (LOG.info if external else LOG.warning)("%s: unresolved reference %r", obj.path, name)
            return f"`{text}`"
        return f"[`{text}`][{target}]"
