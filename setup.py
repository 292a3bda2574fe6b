"""Map the top-level folders onto the ``blastfsi`` namespace.

``core/``, ``plugins/`` and ``coupling/`` install as ``blastfsi.core``, ``blastfsi.plugins`` and
``blastfsi.coupling``; ``blastfsi`` itself is a namespace package, so nothing called ``core``
lands at the top of site-packages. The package list is computed so a new sub-package needs no
edit here.
"""

from setuptools import find_packages, setup

ROOTS = {"core": "blastfsi.core", "plugins": "blastfsi.plugins", "coupling": "blastfsi.coupling"}

packages, package_dir = [], {}
for folder, name in ROOTS.items():
    package_dir[name] = folder
    packages.append(name)
    packages += [f"{name}.{sub}" for sub in find_packages(folder)]

setup(packages=packages, package_dir=package_dir)
