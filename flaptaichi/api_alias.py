"""`flaptaichi.reliability(...)` and `flaptaichi.sensitivity(...)`: the API functions of the same names as the
sub-packages. Importing a sub-package sets it as the package's attribute, so the sub-package itself is made
callable: calling it calls flaptaichi.api's function; its modules stay where they are."""
from __future__ import annotations

import sys
import types
from typing import Any


class CallablePackage(types.ModuleType):
    """A package that, called, runs `flaptaichi.api.<its last name>` (imported at the call)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from flaptaichi import api

        return getattr(api, self.__name__.rsplit(".", 1)[1])(*args, **kwargs)


def make_callable(name: str) -> None:
    """Make the (already imported) package `name` a CallablePackage."""
    sys.modules[name].__class__ = CallablePackage
