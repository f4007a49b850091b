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
    pth = Path(site.getusersitepackages()) / "chute-build.pth"
    text = build_dir + "\n"
    try:
        if not pth.exists() or pth.read_text() != text:
            pth.parent.mkdir(parents=True, exist_ok=True)
            pth.write_text(text)
            print(f"chute: {pth} puts {build_dir} on the Python path (CHUTE_PYTHON_USER_SITE=OFF: not)",
                  file=sys.stderr)
    except OSError as e:
        # A home one cannot write (a build user without one) must not fail the build.
        print(f"chute: cannot write {pth} ({e.strerror}); `import chute` needs PYTHONPATH={build_dir}",
              file=sys.stderr)
Path(stamp).touch()
