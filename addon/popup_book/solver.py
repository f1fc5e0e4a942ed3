"""The solver, imported from the native module built beside this file.

When it is missing or built for another Python, `module` is None and
`problem` says why and how to build it; the panel shows that."""
import glob
import os
import sys

BUILD_COMMAND = "make build   (in the popup-book source folder; then make install-addon)"

module = None
problem = ""


def _load():
    global module, problem
    try:
        from . import _popup_native
    except ImportError as error:
        here = os.path.dirname(os.path.abspath(__file__))
        built = [os.path.basename(p) for p in glob.glob(os.path.join(here, "_popup_native*"))]
        wanted = "cpython-%d%d" % sys.version_info[:2]
        if not built:
            problem = "the native solver module is missing"
        elif not any(wanted in name for name in built):
            problem = "the native solver module was built for another Python (%s); Blender runs Python %d.%d" % (
                ", ".join(built), *sys.version_info[:2])
        else:
            problem = "the native solver module does not load: %s" % error
        module = None
        return
    module = _popup_native
    problem = ""


def require():
    """The native module, or a RuntimeError whose message says how to build it."""
    if module is None:
        raise RuntimeError("%s; build it with: %s" % (problem, BUILD_COMMAND))
    return module


def error_types():
    """Exceptions that carry a message for the user (the solver's own, bad values, files)."""
    types = [RuntimeError, ValueError, OSError]
    if module is not None:
        types.insert(0, module.PopupError)
    return tuple(types)


_load()
