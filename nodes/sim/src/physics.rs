//! The rapier world each vehicle lives in: every set a rapier pipeline steps,
//! for 2D (the car) and 3D (the UAV). Cloning or serialising a world captures
//! its complete state; the pipeline itself holds only scratch buffers, so a
//! clone gets a fresh one and still replays bit for bit.

macro_rules! rapier_world {
    ($rapier:ident) => {
        use $rapier::prelude::*;

        /// A rapier pipeline outside the state: a clone gets a fresh one.
        #[derive(Default)]
        struct Pipeline(PhysicsPipeline);

        impl Clone for Pipeline {
            fn clone(&self) -> Self {
                Pipeline(PhysicsPipeline::new())
            }
        }

        /// All the sets of one rapier world.
        #[derive(Clone, serde::Serialize, serde::Deserialize)]
        pub struct World {
            pub integration: IntegrationParameters,
            pub islands: IslandManager,
            pub broad_phase: BroadPhaseBvh,
            pub narrow_phase: NarrowPhase,
            pub bodies: RigidBodySet,
            pub colliders: ColliderSet,
            pub impulse_joints: ImpulseJointSet,
            pub multibody_joints: MultibodyJointSet,
            pub soft_bodies: SoftBodySet,
            pub ccd: CCDSolver,
            #[serde(skip)]
            pipeline: Pipeline,
        }

        impl World {
            /// An empty world stepping `dt` seconds at a time, holding `bodies` and `colliders`.
            pub fn new(dt: f32, bodies: RigidBodySet, colliders: ColliderSet) -> World {
                World {
                    integration: IntegrationParameters { dt, ..IntegrationParameters::default() },
                    islands: IslandManager::new(),
                    broad_phase: BroadPhaseBvh::default(),
                    narrow_phase: NarrowPhase::new(),
                    bodies,
                    colliders,
                    impulse_joints: ImpulseJointSet::new(),
                    multibody_joints: MultibodyJointSet::new(),
                    soft_bodies: SoftBodySet::new(),
                    ccd: CCDSolver::new(),
                    pipeline: Pipeline::default(),
                }
            }

            /// Advances the world one step under `gravity`.
            pub fn step(&mut self, gravity: Vector) {
                self.pipeline.0.step(
                    gravity,
                    &self.integration,
                    &mut self.islands,
                    &mut self.broad_phase,
                    &mut self.narrow_phase,
                    &mut self.bodies,
                    &mut self.colliders,
                    &mut self.impulse_joints,
                    &mut self.multibody_joints,
                    &mut self.soft_bodies,
                    &mut self.ccd,
                    &(),
                    &(),
                );
            }
        }
    };
}

/// The car's planar world (rapier2d).
pub mod world2 {
    rapier_world!(rapier2d);
}

/// The UAV's world (rapier3d).
pub mod world3 {
    rapier_world!(rapier3d);
}
