"""Package discovery: every ``toeid.*`` sub-package, plus ``cli/`` installed as ``toeid_cli``."""

from setuptools import find_packages, setup

setup(packages=[*find_packages(include=["toeid", "toeid.*"]), "toeid_cli"])
