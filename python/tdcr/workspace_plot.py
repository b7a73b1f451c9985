"""Kept for old imports: the workspace plots live in :mod:`tdcr.plot.workspace`."""

from __future__ import annotations

from .plot.workspace import plot_workspace, plot_workspace_slice

__all__ = ["plot_workspace", "plot_workspace_slice"]
