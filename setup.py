"""Map the top-level folders onto the ``blastfsi`` package.

``blastfsi/`` (the public API, ``blastfsi/__init__.py``) installs as ``blastfsi``; ``core/``,
``plugins/``, ``coupling/`` and ``tools/`` install as ``blastfsi.core``, ``blastfsi.plugins``,
``blastfsi.coupling`` and ``blastfsi.tools``, so nothing called ``core`` lands at the top of
site-packages. The package list is computed so a new sub-package needs no edit here.
"""

from setuptools import find_packages, setup

ROOTS = {"core": "blastfsi.core", "plugins": "blastfsi.plugins", "coupling": "blastfsi.coupling",
         "tools": "blastfsi.tools"}

packages, package_dir = ["blastfsi"], {"blastfsi": "blastfsi"}
for folder, name in ROOTS.items():
    package_dir[name] = folder
    packages.append(name)
    packages += [f"{name}.{sub}" for sub in find_packages(folder)]

#: data-only packages: {name: (folder, files)}
DATA = {"blastfsi.docs": ("docs", ["*.md", "*/*.md", "figures/*.png", "examples/*.py"]),
        "blastfsi.examples": ("examples", ["*.toml", "studies/*.toml"])}
package_data = {}
for name, (folder, files) in DATA.items():
    package_dir[name] = folder
    packages.append(name)
    package_data[name] = files

setup(packages=packages, package_dir=package_dir, package_data=package_data)
