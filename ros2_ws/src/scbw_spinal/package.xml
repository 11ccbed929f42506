<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>scbw_spinal</name>
  <version>0.1.0</version>
  <description>SCBW spinal cord: five-pulse pattern generator, W_PG synergies, segmental reflex, alpha-motor summation, voluntary pulses (Jo 2008, Sections 2.2.1, 2.2.4).</description>
  <maintainer email="scbw-maintainers@example.org">SCBW developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>scbw_core</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
