"""PlatformIO extra_scripts hook: passes KIWI_BUILD_ID, the Makefile's value (tools/build_id.py).

A post script, so that the define reaches the project's sources only (projenv), as in the
Makefile, and a new commit does not rebuild the Arduino core.
"""
import importlib.util
import os

Import("env", "projenv")  # noqa: F821 (SCons provides both to post scripts)

_root = env.subst("$PROJECT_DIR")  # noqa: F821
_spec = importlib.util.spec_from_file_location("kiwi_build_id", os.path.join(_root, "tools", "build_id.py"))
_module = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_module)
projenv.Append(CPPDEFINES=[("KIWI_BUILD_ID", "%dUL" % _module.build_id(_root))])  # noqa: F821
