from setuptools import setup

package_name = "scbw_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="SCBW developers",
    maintainer_email="scbw-maintainers@example.org",
    description="SCBW runs: headless runner, command line, benchmarks, tuning.",
    license="Apache-2.0",
    entry_points={
        'console_scripts': ['scbw = scbw_bringup.cli:main', 'scbw_recorder_node = scbw_bringup.recorder_node:main'],
    },
)
