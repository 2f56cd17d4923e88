<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>io.hapticon.Hapticon</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>MIT</project_license>
  <name>Hapticon</name>
  <summary>Operator console for 7-DoF delta haptic devices</summary>
  <description>
    <p>
      Hapticon operates a 7-DoF haptic device built on a Clavel delta mechanism with a serial
      wrist and a gripper. Connect to the device over CANopen or to the built-in simulator,
      calibrate it, and watch the handle's live position, velocity and acceleration estimates.
    </p>
    <p>Features:</p>
    <ul>
      <li>Loads and validates device description files</li>
      <li>Closed-form kinematics and rigid-body dynamics of the mechanism</li>
      <li>Interactive tuning of the Kalman filter, with live plots</li>
      <li>Workspace and accuracy maps</li>
      <li>A headless command-line tool for scripting and testing</li>
    </ul>
  </description>
  <launchable type="desktop-id">io.hapticon.Hapticon.desktop</launchable>
  <categories>
    <category>Science</category>
    <category>Engineering</category>
  </categories>
  <provides>
    <binary>hapticon</binary>
    <binary>hapticon-cli</binary>
  </provides>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="0.1.0" date="2026-12-13"/>
  </releases>
</component>
