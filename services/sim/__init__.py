"""The MuJoCo robot cell: scenes, a simulated teacher and a simulated F/T sensor."""
