from __future__ import annotations
class MujocoModelMap: pass
def from_model(*a, **k): raise NotImplementedError
