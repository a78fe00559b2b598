"""The runway simulator's spin-up drive: an electric motor with a PI speed loop (§2.1, §2.4).

    e = omega_set - omega_drum
    T = clip(Kp e + Ki * integral(e), -T_lim(omega), T_lim(omega)),  T_lim = min(T_max, P_max / |omega|)

The integrator is held while the torque saturates (conditional-integration anti-windup). The loop
runs at the controller period and is disconnected (T = 0, integrator reset) once the descent
starts: the paper's "simplified speed control loop, which is then disconnected as a non-zero
position command is issued to the moving platform". Torque acts on the drum hinge.
"""

from __future__ import annotations

from elisa_twin.model.params import DrumMotor


class DrumDrive:
    def __init__(self, motor: DrumMotor):
        self.p = motor
        self.period = 0.0
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self.torque = 0.0

    def torque_limit(self, omega: float) -> float:
        return min(self.p.max_torque, self.p.max_power / max(abs(omega), 1e-9))

    def step(self, t: float, omega_set: float, engaged: bool, meas) -> float:
        if not engaged:
            self.reset()
            return 0.0
        err = omega_set - meas.drum_speed
        limit = self.torque_limit(meas.drum_speed)
        raw = self.p.speed_gain * err + self.p.integral_gain * (self.integral + err * self.period)
        if -limit < raw < limit:
            self.integral += err * self.period
        self.torque = max(-limit, min(limit, self.p.speed_gain * err + self.p.integral_gain * self.integral))
        return self.torque
