"""The build of dmpjoin's optional compiled engine; everything else is in pyproject.toml.

``optional=True``: where no C compiler (or no Python headers) is found the package still
installs and runs its numpy engine (dmpjoin._native). ``make test`` requires the
compiled one (DMPJOIN_ENGINE=compiled).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[Extension("dmpjoin._compiled", sources=["src/dmpjoin/_compiled.c"], optional=True)]
)
