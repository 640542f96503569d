"""inertia_lab: an emulated tracked-vehicle inertia test lab on ROS 2 Jazzy.

References: Alexa, Coropețchi, Vasile, Oncioiu, "Considerations for Determining the
Coefficient of Inertia Masses for a Tracked Vehicle", Sensors 2020, 20, 5587.
"""

__version__ = '0.1.0'
