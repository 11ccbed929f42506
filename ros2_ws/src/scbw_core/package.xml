<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>scbw_core</name>
  <version>0.1.0</version>
  <description>Parameter files, their validation, and the transmission-delay line shared by all SCBW packages.</description>
  <maintainer email="scbw-maintainers@example.org">SCBW developers</maintainer>
  <license>Apache-2.0</license>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
