"""ament_python package definition of feature4irl_ros (also pip-installable)."""

from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "feature4irl_ros"


def shipped_data_files() -> list[tuple[str, list[str]]]:
    """bags/ (shipped experts and demonstration bags) under share/<package>/bags, folder by folder."""
    folders = [Path("bags"), *sorted(p for p in Path("bags").rglob("*") if p.is_dir())]
    return [(f"share/{PACKAGE}/{folder}", [str(f) for f in sorted(folder.iterdir()) if f.is_file()])
            for folder in folders]


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={PACKAGE: ["py.typed", "data/*.json", "data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        *shipped_data_files(),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="feature4irl_ros maintainers",
    maintainer_email="maintainers@feature4irl.dev",
    description="Automated feature selection for inverse reinforcement learning as ROS 2 nodes.",
    license="MIT",
    extras_require={"test": ["pytest"]},
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            f"simulator = {PACKAGE}.nodes.simulator:main",
            f"expert = {PACKAGE}.nodes.expert:main",
            f"selector = {PACKAGE}.nodes.selector:main",
            f"irl = {PACKAGE}.nodes.irl:main",
            f"feature4irl = {PACKAGE}.cli:main",
        ],
    },
)
