def test_in_free_space_a_rigid_peg_follows_both_set_points_and_ends_by_turn():
    # A rigid body (0.5 kg, 2e-3 kg m^2 about the reference point), the law every 1 ms.
    record = record6(
        execution={"speed_m_s": 0.02, "travel_m": 0.02},
        rotation={"speed_rad_s": 0.2, "travel_rad": 0.1},
    )
    mass, inertia, dt = 0.5, 2e-3, PERIOD_S
    controller = ImpedanceController6D(record, mass_kg=mass, period_s=dt)
    position, orientation = np.zeros(3), pose_law.exp([0.05, 0.0, 0.0])
    velocity, spin = np.zeros(3), np.zeros(3)
    controller.start(0.0, position, orientation)
    start = orientation.copy()
    lags = []
    for i in range(1, 5000):
        wrench = controller.update(i * dt, state(position, orientation, velocity, spin))
        if controller.stop_reason is not None:
            break
        velocity = velocity + wrench[:3] / mass * dt  # semi-implicit Euler
        spin = spin + wrench[3:] / inertia * dt
        position = position + velocity * dt
        orientation = pose_law.multiply(pose_law.exp(spin * dt), orientation)
        set_position, set_orientation = controller.setpoint
        lags.append(pose_law.angle_between(set_orientation, orientation))
    assert controller.stop_reason is StopReason.TURN
    t = i * dt
    assert t == pytest.approx(0.125 / 0.2, rel=0.05)  # the learned turn and its margin
    turned = pose_law.orientation_error(orientation, start)
    assert np.degrees(np.arccos(turned[2] / np.linalg.norm(turned))) < 2.0  # about z
    assert position[2] == pytest.approx(-0.02 * t, rel=0.05)  # sank along the direction
    assert max(lags[len(lags) // 2 :]) < math.radians(1.0)  # tracking the turning set-point
