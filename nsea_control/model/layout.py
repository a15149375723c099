"""Slots of the compiled model: state vector, sensed signals, exogenous inputs, parameter rows.

Every scenario of a batch is a row of plain arrays (read as tuples of floats by the compiled
code), so that one compiled integrator runs any composition of components over any batch. The
names below are the contract between the
components (:mod:`~nsea_control.model.motor`, ``friction``, ``gearbox``, ``spring``, ``output``,
``sensors``), the composed right-hand side (:mod:`~nsea_control.model.actuator`), the controllers
and the integrator. Units are SI.

State of the paper's composition (2 plant states; the integrator stacks the plant states and, in
the last ``N_Z`` entries, the continuous controller states into one tuple):

====  ===========  ==========================================================================
slot  name         meaning
====  ===========  ==========================================================================
0     ``delta``    motor angle relative to the output, ``theta - n q`` [rad]; the deflection
                   of a rigid gearbox is ``alpha = delta / n`` (with backlash the spring's is
                   the dead zone of ``delta / n``: :mod:`~nsea_control.model.gearbox`). With an
                   imposed output motion the motion enters exactly (``delta' = omega - n q'``)
                   and the truncation error of the integrator scales with the deflection, not
                   with the output travel.
1     ``omega``    motor speed ``theta'`` [rad/s]
====  ===========  ==========================================================================

With a load on the output (:class:`~nsea_control.model.output.Load`) the output's motion is
state, appended after the motor side's:

====  ===========  ==========================================================================
2     ``q``        output (load) angle [rad]
3     ``q_dot``    output (load) speed [rad/s]
====  ===========  ==========================================================================

With the motor electrics and a PI current loop on them
(:class:`~nsea_control.model.motor.CurrentLoopDrive`) the winding current and the loop's
integral follow, after the output side's states (slot ``PF_X_I`` of the parameter row says
where):

====  ===========  ==========================================================================
n     ``i``        winding current [A]: ``L i' = v - R_w i - k_e omega``
n+1   ``xi``       integral part of the current loop's voltage [V]
====  ===========  ==========================================================================

Exogenous inputs ``w``: ``W_Q`` imposed output angle [rad], ``W_QD`` its rate [rad/s].

Sensed signals ``y`` (what a controller may read; exact sensing passes the physical values,
:class:`~nsea_control.model.sensors.Sensors` the encoders' counts):
``Y_ALPHA`` deflection [rad] from the encoders, ``theta_enc/n - q_enc``; ``Y_ALPHA_DOT`` its rate
[rad/s] (velocity sensing, used by continuous laws); ``Y_OMEGA`` motor speed [rad/s];
``Y_THETA`` motor angle [rad]; ``Y_Q`` output angle [rad]; ``Y_QD`` output speed [rad/s].
"""

from __future__ import annotations

__all__ = [
    "DRIVE_STATE_NAMES",
    "DRIVE_STATE_UNITS",
    "LOAD_STATE_NAMES",
    "LOAD_STATE_UNITS",
    "N_PF",
    "N_W",
    "N_X_MAX",
    "N_Y",
    "N_Z",
    "PF_ALPHA_MAX",
    "PF_ALPHA_MIN",
    "PF_ALPHA_OFFSET",
    "PF_BACKLASH_HALF",
    "PF_B_L",
    "PF_DELAY",
    "PF_DRIVE",
    "PF_DRIVE_LIMIT",
    "PF_DRIVE_TS",
    "PF_FRICTION",
    "PF_GEAR_INV_W_EPS",
    "PF_GEAR_LOSS_1",
    "PF_GEAR_LOSS_2",
    "PF_G_M",
    "PF_INV_I_M",
    "PF_INV_J_L",
    "PF_INV_L",
    "PF_INV_MOTOR_QUANTUM",
    "PF_INV_N",
    "PF_INV_OUTPUT_QUANTUM",
    "PF_INV_W_EPS",
    "PF_INV_W_S",
    "PF_KI",
    "PF_KP",
    "PF_K_E",
    "PF_K_ENV",
    "PF_MOTOR_QUANTUM",
    "PF_N",
    "PF_NOISE_SEED",
    "PF_N_X",
    "PF_OUTPUT",
    "PF_OUTPUT_QUANTUM",
    "PF_R_M",
    "PF_R_W",
    "PF_SCENARIO",
    "PF_SENSORS",
    "PF_SPRING",
    "PF_SPRING_C0",
    "PF_SPRING_C1",
    "PF_SPRING_C2",
    "PF_SPRING_LEN",
    "PF_SPRING_OFF",
    "PF_TAU_C",
    "PF_TAU_D",
    "PF_TAU_SC",
    "PF_TORQUE_NOISE",
    "PF_TORQUE_OFFSET",
    "PF_V_BUS",
    "PF_X_I",
    "SPRING_SLOTS",
    "STATE_NAMES",
    "STATE_UNITS",
    "W_Q",
    "W_QD",
    "X_DELTA",
    "X_OMEGA",
    "X_Q",
    "X_QD",
    "Y_ALPHA",
    "Y_ALPHA_DOT",
    "Y_OMEGA",
    "Y_Q",
    "Y_QD",
    "Y_THETA",
]

X_DELTA = 0
X_OMEGA = 1
N_X_MAX = 14
STATE_NAMES = ("delta", "omega")
STATE_UNITS = ("rad", "rad/s")
X_Q = 2
X_QD = 3
DRIVE_STATE_NAMES = ("i", "xi")
DRIVE_STATE_UNITS = ("A", "V")
LOAD_STATE_NAMES = ("q", "q_dot")
LOAD_STATE_UNITS = ("rad", "rad/s")

W_Q = 0
W_QD = 1
N_W = 2

Y_ALPHA = 0
Y_ALPHA_DOT = 1
Y_OMEGA = 2
Y_THETA = 3
Y_Q = 4
Y_QD = 5
N_Y = 6

# plant parameter row (one float row; the compiled code reads it as a tuple)
PF_INV_I_M = 0  # 1 / I_m [1/(kg m^2)]
PF_G_M = 1  # torque constant [Nm/A]
PF_R_M = 2  # motor-side viscous friction [Nms/rad]
PF_N = 3  # gear ratio [-]
PF_INV_N = 4  # 1 / n [-]
PF_SPRING = 5  # the spring encoding, SPRING_SLOTS floats (kind, c0, c1, c2, offset, length)
PF_SPRING_C0, PF_SPRING_C1, PF_SPRING_C2, PF_SPRING_OFF, PF_SPRING_LEN = 6, 7, 8, 9, 10
PF_ALPHA_MIN = 11  # start of the spring's range [rad]
PF_ALPHA_MAX = 12  # end of the spring's range [rad]
PF_DRIVE_LIMIT = 13  # current the drive can deliver [A] (inf: none)
PF_OUTPUT = 14  # output side: 0 fixed, 1 imposed motion, 2 load
PF_N_X = 15  # number of plant states
PF_FRICTION = 16  # friction law: 0 viscous (eq 7), 1 viscous + Coulomb + Stribeck
PF_TAU_C = 17  # Coulomb torque [Nm]
PF_TAU_SC = 18  # Stribeck excess tau_s - tau_c [Nm]
PF_INV_W_S = 19  # 1 / Stribeck speed [s/rad]
PF_INV_W_EPS = 20  # 1 / sign-regularisation speed [s/rad]
PF_INV_J_L = 21  # 1 / load inertia [1/(kg m^2)]
PF_B_L = 22  # load damping [Nms/rad]
PF_K_ENV = 23  # environment stiffness on the load [Nm/rad]
PF_TAU_D = 24  # disturbance torque on the load [Nm]
PF_DRIVE = 25  # drive: 0 ideal current source, 1 PI current loop on the motor electrics
PF_INV_L = 26  # 1 / winding inductance [1/H]
PF_R_W = 27  # winding resistance [Ohm]
PF_K_E = 28  # back-EMF constant [V s/rad] (= g_m in SI)
PF_V_BUS = 29  # bus voltage: the drive's output saturates at +-V_bus [V]
PF_KP = 30  # current loop proportional gain [V/A]
PF_KI = 31  # current loop integral gain [V/(A s)]
PF_DRIVE_TS = 32  # current loop sample period [s]
PF_X_I = 33  # slot of the current state in the state tuple (the PI integral follows it)
PF_GEAR_LOSS_1 = 34  # gearbox efficiency: (1/eta - eta)/2, the odd part of the loss factor [-]
PF_GEAR_LOSS_2 = 35  # gearbox efficiency: (1/eta + eta)/2 - 1, the even part [-]
PF_GEAR_INV_W_EPS = 36  # 1 / speed scale of the power-flow regularisation [s/rad]
PF_BACKLASH_HALF = 37  # half the backlash, output side [rad] (0: none)
# 38-48: sensors
PF_SENSORS = 38  # 0 exact sensing, 1 encoders / torque noise / delay (the Sensors component)
PF_MOTOR_QUANTUM = 39  # motor encoder step 2 pi / motor_cpr [rad] (0: exact)
PF_OUTPUT_QUANTUM = 40  # output encoder step 2 pi / output_cpr [rad] (0: exact)
PF_TORQUE_NOISE = 41  # standard deviation of the torque-reading noise [Nm]
PF_NOISE_SEED = 42  # seed of the noise (an integer below 2**32, as a float)
PF_DELAY = 43  # delay of the readings in whole controller samples
PF_SCENARIO = 44  # index of the scenario in its batch (set per run; keys the noise)
PF_INV_MOTOR_QUANTUM = 45  # motor_cpr / (2 pi) [1/rad]
PF_INV_OUTPUT_QUANTUM = 46  # output_cpr / (2 pi) [1/rad]
PF_ALPHA_OFFSET = 47  # zero error of the deflection reading [rad] (added to the sensed alpha)
PF_TORQUE_OFFSET = 48  # zero error of the torque reading [Nm] (added with the noise, sampled)
N_PF = 56

SPRING_SLOTS = 6
N_Z = 2
"""Continuous controller states: the last two entries of the stacked state tuple."""
