"""Type aliases of the public API (issue 18): numpy arrays by dtype, parameters, paths.

Checked by mypy in the test suite (``test/test_types.py``; configuration in setup.cfg).
"""

import os
from collections.abc import Mapping, Sequence
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

#: An ndarray of float64, any shape (the docstrings give the shapes and units).
FloatArray: TypeAlias = npt.NDArray[np.float64]
#: An ndarray of bool.
BoolArray: TypeAlias = npt.NDArray[np.bool_]
#: Anything numpy takes as an array (a list, a tuple, an ndarray, a number).
ArrayLike: TypeAlias = npt.ArrayLike
#: A cable property: one value for every cable, or one per cable (ndarray (m,)).
CableValue: TypeAlias = float | FloatArray
#: Flat ROS parameters: name -> value.
Parameters: TypeAlias = Mapping[str, Any]
#: A file name.
StrPath: TypeAlias = str | os.PathLike[str]
#: A short vector (3 values, a quaternion's 4) given as numbers or an array: what is
#: iterated or indexed, not only handed to numpy.
Vector: TypeAlias = Sequence[float] | FloatArray
