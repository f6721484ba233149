"""Builds the installable add-on zip (Blender: Edit > Preferences > Add-ons > Install...):

    python3 blender/package_addon.py [-o smoothcontact_blender.zip] [--lib PATH | --no-lib]

The zip holds smoothcontact_blender/ with the ctypes binding under python/smoothcontact/
and, unless --no-lib, the shared library under lib/libsmoothcontact.so (default: the
repository's newest build, target/release/ or target/release/deps/). Without a bundled
library the add-on uses its preference "Library", then $SMOOTHCONTACT_LIB, the prefix in
$SMOOTHCONTACT_PREFIX and the system's loader path.
"""

import argparse
import os
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ADDON = "smoothcontact_blender"


def python_files(directory):
    for name in sorted(os.listdir(directory)):
        if name.endswith(".py"):
            yield os.path.join(directory, name), name


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default=os.path.join(ROOT, "out", ADDON + ".zip"))
    parser.add_argument("--lib", help="the libsmoothcontact.so to bundle")
    parser.add_argument("--no-lib", action="store_true", help="bundle no library")
    args = parser.parse_args(argv)

    library = None
    if not args.no_lib:
        library = args.lib
        if library is None:
            sys.path.insert(0, os.path.join(ROOT, "python"))
            import smoothcontact

            found = smoothcontact._repo_candidates()
            if not found:
                parser.error("no library built (cargo build --release), give --lib PATH or --no-lib")
            library = found[0]
        if not os.path.isfile(library):
            parser.error("--lib %s: no such file" % library)

    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with zipfile.ZipFile(args.output, "w", zipfile.ZIP_DEFLATED) as z:
        for path, name in python_files(os.path.join(HERE, ADDON)):
            z.write(path, "%s/%s" % (ADDON, name))
        for path, name in python_files(os.path.join(ROOT, "python", "smoothcontact")):
            z.write(path, "%s/python/smoothcontact/%s" % (ADDON, name))
        if library:
            z.write(library, "%s/lib/libsmoothcontact.so" % ADDON)
    print("%s%s" % (args.output, " (library: %s)" % library if library else " (no library)"))


if __name__ == "__main__":
    main()
