# Kitchen scenes for the simulated Stretch 3 (see stretch_pref.sim.scene.SceneConfig).
# World frame: x east, y north, metres; angles in degrees, counter-clockwise from +x.
# The user sits at a table in a wheelchair; `facing_deg` turns them, `approach` says from
# which of their sides the robot comes to place the object. The three presets put the open
# kitchen at the user's front, left and right.
front:
  description: The robot comes to the far side of the user's table, face to face.
  user: {x: 3.6, y: -0.6, facing_deg: 180}
  approach: front
left:
  description: The user faces north; the robot comes along their left side.
  user: {x: 3.6, y: -0.6, facing_deg: 90}
  approach: left
right:
  description: The user faces south; the robot comes along their right side.
  user: {x: 3.6, y: -0.5, facing_deg: -90}
  approach: right
