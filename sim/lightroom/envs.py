"""The light room's Gymnasium ids, registered from one place: by the
installed package's import hook (brickrl_sim._gym_hook), by the
`gymnasium.envs` entry point (for Gymnasium versions that read it), and by
`import brickrl_sim.lightroom.gym`."""

from __future__ import annotations

ENV_ID = "lightroom/LightRoom-v0"
# The default room's limit (60 s at 10 steps a second); LightRoomEnv itself
# ends an episode at its own room's limit, so a room with a longer one needs
# gym.make(..., max_episode_steps=N).
MAX_EPISODE_STEPS = 600


def register_envs() -> None:
    import gymnasium

    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(
        id=ENV_ID,
        entry_point="brickrl_sim.lightroom.gym:LightRoomEnv",
        vector_entry_point="brickrl_sim.lightroom.gym:LightRoomVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
