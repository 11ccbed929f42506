from setuptools import setup

package_name = "scbw_spinal"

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
    description="SCBW spinal cord: five-pulse pattern generator, W_PG synergies, segmental reflex, alpha-motor summation, voluntary pulses (Jo 2008, Sections 2.2.1, 2.2.4).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["scbw_spinal_node = scbw_spinal.spinal_node:main"],
    },
)
