//! A tree with its force elements as one ODE system for [`crate::integrate::dynamic::Rk4Dyn`].
//!
//! State layout: `y = [q (nq), v (nv), W_in, W_diss]`: the tree's coordinates and velocities,
//! then two quadrature states, the work put in by the elements (actuators, J) and the energy
//! they dissipated (J), integrated with the motion so an energy balance closes to the
//! integrator's accuracy. After each step the quaternions are renormalised.

use super::elements::ForceElement;
use super::tree::{Tree, Workspace};
use crate::integrate::dynamic::DynSystem;

/// A control law that reads the elements' results of the same evaluation (a traction law
/// needs the wheel loads) and adds joint forces; applied after every element.
pub trait Controller: Send {
    /// Adds joint forces to `ws.tau` at `(t, q, v)`, after the elements have been applied.
    fn apply(
        &mut self,
        t: f64,
        tree: &Tree,
        q: &[f64],
        v: &[f64],
        ws: &mut Workspace,
        elements: &[Box<dyn ForceElement>],
    );
    /// Power put into the system at the last `apply` (W, signed).
    fn power_in(&self) -> f64;
    /// A boxed copy.
    fn box_clone(&self) -> Box<dyn Controller>;
    /// The concrete controller.
    fn as_any(&self) -> &dyn std::any::Any;
    /// The concrete controller, mutably.
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

impl Clone for Box<dyn Controller> {
    fn clone(&self) -> Self {
        self.box_clone()
    }
}

/// A tree loaded by force elements and an optional controller (see the module docs).
#[derive(Clone)]
pub struct Multibody {
    /// The tree.
    pub tree: Tree,
    /// The force elements, applied in order.
    pub elements: Vec<Box<dyn ForceElement>>,
    /// The controller, applied after the elements.
    pub controller: Option<Box<dyn Controller>>,
    /// Scratch and the kinematics of the last evaluation.
    pub ws: Workspace,
}

impl Multibody {
    /// `tree` with no elements yet.
    pub fn new(tree: Tree) -> Self {
        let ws = tree.workspace();
        Self {
            tree,
            elements: Vec::new(),
            controller: None,
            ws,
        }
    }

    /// Adds an element; returns its index.
    pub fn add(&mut self, e: Box<dyn ForceElement>) -> usize {
        self.elements.push(e);
        self.elements.len() - 1
    }

    /// The concrete element `i`, if it has type `T`.
    pub fn element<T: 'static>(&self, i: usize) -> Option<&T> {
        self.elements.get(i)?.as_any().downcast_ref()
    }

    /// The concrete element `i` mutably, if it has type `T`.
    pub fn element_mut<T: 'static>(&mut self, i: usize) -> Option<&mut T> {
        self.elements.get_mut(i)?.as_any_mut().downcast_mut()
    }

    /// Length of the state vector.
    pub fn state_len(&self) -> usize {
        self.tree.nq() + self.tree.nv() + 2
    }

    /// A state `[q, v, 0, 0]`.
    pub fn state(&self, q: &[f64], v: &[f64]) -> Vec<f64> {
        let mut y = Vec::with_capacity(self.state_len());
        y.extend_from_slice(q);
        y.extend_from_slice(v);
        y.extend_from_slice(&[0.0, 0.0]);
        y
    }

    /// Evaluates kinematics, elements and dynamics at `(t, y)` (the workspace then holds the
    /// kinematics, forces and accelerations of that point).
    pub fn evaluate(&mut self, t: f64, y: &[f64]) {
        let (nq, nv) = (self.tree.nq(), self.tree.nv());
        let (q, v) = (&y[..nq], &y[nq..nq + nv]);
        self.tree.kinematics(q, v, &mut self.ws);
        for e in &mut self.elements {
            e.apply(t, &self.tree, q, v, &mut self.ws);
        }
        if let Some(c) = &mut self.controller {
            c.apply(t, &self.tree, q, v, &mut self.ws, &self.elements);
        }
        self.tree.forward_dynamics(&mut self.ws);
    }

    /// Kinetic, gravitational and element energy (J) at `y` (evaluates the state).
    pub fn energies(&mut self, t: f64, y: &[f64]) -> (f64, f64, f64) {
        self.evaluate(t, y);
        let nq = self.tree.nq();
        let stored = self
            .elements
            .iter()
            .map(|e| e.potential(&self.tree, &y[..nq], &self.ws))
            .sum();
        (
            self.tree.kinetic_energy(&self.ws),
            self.tree.potential_energy(&self.ws),
            stored,
        )
    }
}

impl DynSystem for Multibody {
    fn len(&self) -> usize {
        self.state_len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (nq, nv) = (self.tree.nq(), self.tree.nv());
        self.evaluate(t, y);
        self.tree.q_dot(&y[..nq], &y[nq..nq + nv], &mut dy[..nq]);
        dy[nq..nq + nv].copy_from_slice(&self.ws.vdot);
        dy[nq + nv] = self.elements.iter().map(|e| e.power_in()).sum::<f64>()
            + self.controller.as_ref().map_or(0.0, |c| c.power_in());
        dy[nq + nv + 1] = self.elements.iter().map(|e| e.dissipation()).sum();
    }

    fn project(&self, y: &mut [f64]) {
        let nq = self.tree.nq();
        self.tree.normalise(&mut y[..nq]);
    }
}
