"""aerom: free-floating kinematics, base-pose integration and trajectory planning of an aerial
robotic manipulator (the compiled bindings, aerom._core, re-exported here), and aerom.sweep,
parameter studies on Dask."""
from ._core import *  # noqa: F401,F403
from ._core import __version__  # noqa: F401

__all__ = [name for name in dir() if not name.startswith("_")]
