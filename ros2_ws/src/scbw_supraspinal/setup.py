from setuptools import setup

package_name = "scbw_supraspinal"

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
    description="SCBW supraspinal system: cerebro-cerebellar COM channel and vestibulospinal trunk reflex (Jo 2008, Section 2.2.2).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["scbw_supraspinal_node = scbw_supraspinal.supraspinal_node:main"],
    },
)
