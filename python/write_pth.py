"""Writes chute-build.pth into the user site-packages of this interpreter,
naming the build's python directory, then touches the stamp file. Run by the
build (python/CMakeLists.txt, option CHUTE_PYTHON_USER_SITE)."""
import site
import sys
from pathlib import Path

build_dir, stamp = sys.argv[1], sys.argv[2]
if not site.ENABLE_USER_SITE:
    print("chute: the user site-packages is disabled; `import chute` needs PYTHONPATH=" + build_dir, file=sys.stderr)
else:
    user_site = Path(site.getusersitepackages())
    user_site.mkdir(parents=True, exist_ok=True)
    pth = user_site / "chute-build.pth"
    text = build_dir + "\n"
    if not pth.exists() or pth.read_text() != text:
        pth.write_text(text)
        print(f"chute: {pth} puts {build_dir} on the Python path (CHUTE_PYTHON_USER_SITE=OFF: not)", file=sys.stderr)
Path(stamp).touch()
