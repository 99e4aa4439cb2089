# Builds the `idmp` extension with the repository's own CMake build (-DIDMP_BUILD_PYTHON=ON, only the
# idmp_python target) and installs the resulting module, so pip needs no compiler logic of its own and
# no network: run with --no-build-isolation to use the system setuptools (see python/README.md).
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def project_version():
    # The single source of the version is project(VERSION) in the top-level CMakeLists.txt.
    text = (REPO / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*idmp\s+VERSION\s+([0-9.]+)", text)
    if not m:
        raise RuntimeError(f"{REPO / 'CMakeLists.txt'}: no project(idmp VERSION x.y.z)")
    return m.group(1)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        if shutil.which("cmake") is None:
            raise RuntimeError("idmp: cmake is not on PATH (Debian: scripts/setup.sh installs it)")
        target = Path(self.get_ext_fullpath(ext.name)).resolve()
        build_dir = Path(os.environ.get("IDMP_CMAKE_BUILD_DIR") or Path(self.build_temp) / "cmake").resolve()
        configure = [
            "cmake", "-S", str(REPO), "-B", str(build_dir),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DIDMP_BUILD_PYTHON=ON",
            "-DIDMP_BUILD_TESTS=OFF", "-DIDMP_BUILD_EXAMPLES=OFF", "-DIDMP_BUILD_PERF=OFF",
            f"-DPYTHON_EXECUTABLE={sys.executable}",
        ]
        if shutil.which("ninja") and not (build_dir / "CMakeCache.txt").exists():
            configure += ["-G", "Ninja"]
        configure += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        jobs = os.environ.get("IDMP_BUILD_JOBS") or str(os.cpu_count() or 1)
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "idmp_python", "-j", jobs], check=True)
        built = sorted((build_dir / "python").glob("idmp*.so"))
        if len(built) != 1:
            raise RuntimeError(f"idmp: expected one idmp*.so in {build_dir / 'python'}, found {built}")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built[0], target)


setup(
    version=project_version(),
    ext_modules=[CMakeExtension("idmp")],
    packages=[],  # the module is the extension alone; stops setuptools reading src/ as a package tree
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
