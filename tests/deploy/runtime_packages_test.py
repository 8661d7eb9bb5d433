#!/usr/bin/python3
"""The Docker runtime stage installs what the programs load: every shared
library of the built programs (ldd) belongs to a package listed in
deploy/runtime-packages.txt or pulled in by their Depends / Pre-Depends
(what `apt-get install --no-install-recommends` installs); the libraries
the programs link themselves are listed directly; the list holds only
installed, non -dev packages, each of them needed.
  runtime_packages_test.py --source DIR --binary BIN [--binary BIN ...]"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import unittest

ARGS = None


def read_list(path):
    with open(path) as f:
        return [w for line in f for w in line.split("#", 1)[0].split()]


def shared_libraries(binary):
    """{soname: resolved path} of everything `ldd` loads; raises on a
    library ldd cannot find."""
    out = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
    libs = {}
    for line in out.splitlines():
        line = line.strip()
        if "not found" in line:
            raise AssertionError("%s: %s" % (binary, line))
        m = re.match(r"(\S+) => (\S+) \(0x", line) or re.match(r"(/\S+) \(0x", line)
        if not m:
            continue  # linux-vdso.so.1 (0x...)
        libs[m.group(1)] = m.group(2) if m.lastindex == 2 else m.group(1)
    return libs


def path_variants(path):
    """dpkg knows a file under the path its package shipped it at, which
    on merged-/usr systems may differ from where it is found."""
    out = []
    for p in (path, os.path.realpath(path)):
        out.append(p)
        if p.startswith("/usr/lib/") or p.startswith("/usr/lib64/"):
            out.append(p[len("/usr"):])
        elif p.startswith("/lib/") or p.startswith("/lib64/"):
            out.append("/usr" + p)
    return list(dict.fromkeys(out))


def file_owners():
    """{path: package} of every file the installed packages ship (dpkg's
    file lists; one `dpkg -S` per library would take minutes)."""
    owners = {}
    info = "/var/lib/dpkg/info"
    for name in os.listdir(info):
        if name.endswith(".list"):
            package = name[:-len(".list")].split(":")[0]
            with open(os.path.join(info, name), errors="replace") as f:
                for line in f:
                    owners.setdefault(line.rstrip("\n"), package)
    return owners


def owner(path, owners):
    """The package that ships `path`, or None. The resolved file first: an
    alternatives link belongs to no package."""
    for p in reversed(path_variants(path)):
        if p in owners:
            return owners[p]
    return None


def needed(binary):
    """The sonames `binary` itself links (DT_NEEDED)."""
    out = subprocess.run(["readelf", "-d", binary], capture_output=True, text=True,
                         check=True).stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out)


def parse_depends(text):
    """'a (>= 1) | b, c:any' -> [['a', 'b'], ['c']]"""
    groups = []
    for group in text.split(","):
        alts = [re.sub(r"\(.*?\)|\[.*?\]|<.*?>", "", a).strip().split(":")[0]
                for a in group.split("|")]
        alts = [a for a in alts if a]
        if alts:
            groups.append(alts)
    return groups


def installed_packages():
    """{package: depends groups} and {virtual name: [providers]} of the
    installed packages."""
    out = subprocess.run(
        ["dpkg-query", "-W", "-f=${db:Status-Abbrev}\t${Package}\t${Provides}\t${Pre-Depends}, ${Depends}\n"],
        capture_output=True, text=True, check=True).stdout
    depends, provides = {}, {}
    for line in out.splitlines():
        status, name, prov, deps = line.split("\t")
        if not status.startswith("ii"):
            continue
        depends[name] = parse_depends(deps)
        for p in parse_depends(prov):
            provides.setdefault(p[0], []).append(name)
    return depends, provides


def closure(roots, depends, provides):
    """The packages apt installs for `roots`: a dependency group already
    satisfied by a chosen package adds nothing, else its first installed
    alternative (or a provider of it) is added."""
    chosen = set(roots)
    queue = list(roots)
    while queue:
        pkg = queue.pop(0)
        for alts in depends.get(pkg, []):
            if any(a in chosen or any(p in chosen for p in provides.get(a, [])) for a in alts):
                continue
            for a in alts:
                pick = a if a in depends else next(iter(sorted(provides.get(a, []))), None)
                if pick:
                    chosen.add(pick)
                    queue.append(pick)
                    break
    return chosen


def simulated_install(packages):
    """What `apt-get install --no-install-recommends packages` installs on a
    system with nothing installed yet (apt's own resolution, simulated over
    the local package lists), or None without package lists."""
    lists = "/var/lib/apt/lists"
    if not any(n.endswith(("_Packages", "_Packages.lz4", "_Packages.gz", "_Packages.xz"))
               for n in os.listdir(lists) if os.path.isdir(lists)):
        return None
    with tempfile.NamedTemporaryFile("w", suffix=".status") as empty:
        r = subprocess.run(["apt-get", "-s", "-o", "Dir::State::status=" + empty.name,
                            "install", "--no-install-recommends"] + packages,
                           capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError("apt-get cannot install the list:\n" + r.stdout + r.stderr)
    return set(re.findall(r"^Inst (\S+)", r.stdout, re.M))


class RuntimePackagesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.listed = read_list(os.path.join(ARGS.source, "deploy/runtime-packages.txt"))
        cls.depends, cls.provides = installed_packages()
        owners = file_owners()
        cls.libs = {}  # path -> the programs that load it
        cls.direct = {}  # path -> the programs that link it themselves
        for b in ARGS.binary:
            libs = shared_libraries(b)
            for path in libs.values():
                cls.libs.setdefault(path, []).append(os.path.basename(b))
            for soname in needed(b):
                cls.direct.setdefault(libs[soname], []).append(os.path.basename(b))
        cls.owners = {path: owner(path, owners) for path in cls.libs}

    def test_list_is_installed_runtime_packages(self):
        self.assertTrue(self.listed)
        self.assertEqual(len(self.listed), len(set(self.listed)), "listed twice")
        for p in self.listed:
            self.assertFalse(p.endswith("-dev"), "%s is a development package" % p)
            self.assertIn(p, self.depends, "%s is not an installed package here" % p)

    def test_every_loaded_library_comes_from_the_installed_packages(self):
        self.assertGreater(len(self.libs), 20, "ldd found suspiciously few libraries")
        unowned = [p for p, o in self.owners.items() if o is None]
        self.assertEqual(unowned, [], "libraries of no package")
        have = closure(self.listed, self.depends, self.provides)
        missing = ["%s (%s, loaded by %s)" % (path, self.owners[path], ", ".join(bins))
                   for path, bins in sorted(self.libs.items()) if self.owners[path] not in have]
        self.assertEqual(missing, [], "not installed by the runtime stage")

    def test_apt_installs_every_loaded_library_from_scratch(self):
        # the same question asked of apt itself, as the image build would:
        # alternatives and virtual packages resolved by apt, not by us
        installed = simulated_install(self.listed)
        if installed is None:
            self.skipTest("no apt package lists (run apt-get update)")
        missing = sorted({self.owners[p] for p in self.libs} - installed)
        self.assertEqual(missing, [], "apt would not install these")
        self.assertNotIn("libblas3", installed, "the reference BLAS would be installed")

    def test_libraries_the_programs_link_are_listed_themselves(self):
        # not only through another package's dependencies, which may change
        unlisted = ["%s (%s, linked by %s)" % (path, self.owners[path], ", ".join(bins))
                    for path, bins in sorted(self.direct.items())
                    if self.owners[path] not in self.listed]
        self.assertEqual(unlisted, [])

    def test_every_listed_package_is_needed(self):
        owners = set(self.owners.values())
        for p in self.listed:
            self.assertIn(p, owners, "%s ships no library the programs load" % p)

    def test_the_programs_use_openblas(self):
        # libtorch's BLAS is Debian's libblas.so.3 alternative: the reference
        # BLAS unless OpenBLAS is installed too (it is ~3x slower)
        blas = [p for p in self.libs if os.path.basename(p).startswith("libblas.so")]
        self.assertEqual(len(blas), 1, blas)
        self.assertIn("openblas", os.path.realpath(blas[0]))
        self.assertIn(self.owners[blas[0]], self.listed)


class ClosureTest(unittest.TestCase):
    def test_alternatives_and_virtual_packages(self):
        depends = {"app": [["libblas3", "libblas.so.3"], ["libc"]], "libblas3": [["libc"]],
                   "openblas": [["libc"]], "libc": [], "x": [["virt"]], "impl": []}
        provides = {"libblas.so.3": ["openblas", "libblas3"], "virt": ["impl"]}
        self.assertEqual(closure(["app"], depends, provides), {"app", "libblas3", "libc"})
        self.assertEqual(closure(["app", "openblas"], depends, provides), {"app", "openblas", "libc"})
        self.assertEqual(closure(["x"], depends, provides), {"x", "impl"})

    def test_parse_depends(self):
        self.assertEqual(parse_depends("a (>= 1.2) | b, c:any (<< 3), "), [["a", "b"], ["c"]])


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    parser.add_argument("--binary", action="append", required=True)
    ARGS, rest = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
