from setuptools import setup

package_name = "scbw_body"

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
    description="SCBW planar body: PyBullet 7-segment biped, 18 muscles, EC(s), knee lock, heel/toe ground model (Jo 2008, Sections 2.1, Appendices A-B).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["scbw_body_node = scbw_body.body_node:main"],
    },
)
