//! Models whose kernel is expensive to build (an FE mesh with its factorization, a DEM
//! specimen with its neighbour lists) but whose evolving state is a plain value.
//!
//! [`Live`] is what such an [`crate::FmuModel`] stores: the configuration, the live
//! kernel (built on first use), and a pending state. Its `Clone` makes a *snapshot*
//! that holds only the kernel's state (cheap, what `fmi*GetFMUState` needs); its
//! `clone_from` restores a snapshot *into* the live kernel (what `fmi*SetFMUState`
//! needs: no rebuild); serde writes (configuration, state), and a deserialized or
//! restored-into-nothing value builds the kernel lazily and then applies the state.

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::model::ModelError;

/// How to build a kernel and move its state in and out.
pub trait Kernel {
    /// Everything the kernel is built from (its identity: snapshots restore only into
    /// a kernel of an equal configuration).
    type Config: Clone + PartialEq + Serialize + DeserializeOwned + std::fmt::Debug;
    /// The evolving state.
    type State: Clone + Serialize + DeserializeOwned;
    /// The kernel.
    type Model;
    /// Builds a kernel from its configuration.
    fn build(config: &Self::Config) -> Result<Self::Model, ModelError>;
    /// The kernel's current state.
    fn state(model: &Self::Model) -> Self::State;
    /// Puts a state into the kernel.
    fn restore(model: &mut Self::Model, state: &Self::State) -> Result<(), ModelError>;
}

/// A kernel that is built once and whose snapshots carry only its state.
pub struct Live<K: Kernel> {
    config: K::Config,
    model: Option<Box<K::Model>>,
    pending: Option<K::State>,
}

impl<K: Kernel> std::fmt::Debug for Live<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Live")
            .field("config", &self.config)
            .field("built", &self.model.is_some())
            .finish()
    }
}

impl<K: Kernel> Live<K> {
    /// A value that builds its kernel from `config` on first use.
    pub fn new(config: K::Config) -> Self {
        Live {
            config,
            model: None,
            pending: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &K::Config {
        &self.config
    }

    /// The live kernel, built (and given the pending state) on first use.
    pub fn get(&mut self) -> Result<&mut K::Model, ModelError> {
        if self.model.is_none() {
            let mut m = K::build(&self.config)?;
            if let Some(s) = self.pending.take() {
                K::restore(&mut m, &s)?;
            }
            self.model = Some(Box::new(m));
        }
        self.model
            .as_deref_mut()
            .ok_or_else(|| ModelError::error("the kernel could not be built"))
    }

    /// The current state (of the kernel, or the pending one).
    pub fn state(&self) -> K::State {
        match (&self.model, &self.pending) {
            (_, Some(s)) => s.clone(),
            (Some(m), None) => K::state(m),
            (None, None) => panic!("a Live holds a kernel or a state; this one was never used"),
        }
    }

    fn has_state(&self) -> bool {
        self.model.is_some() || self.pending.is_some()
    }
}

impl<K: Kernel> Clone for Live<K> {
    fn clone(&self) -> Self {
        Live {
            config: self.config.clone(),
            model: None,
            pending: self.has_state().then(|| self.state()),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        let state = source.has_state().then(|| source.state());
        if self.config == source.config
            && let (Some(m), Some(s)) = (self.model.as_deref_mut(), state.as_ref())
            && K::restore(m, s).is_ok()
        {
            self.pending = None;
            return;
        }
        self.config = source.config.clone();
        self.model = None;
        self.pending = state;
    }
}

#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
struct Saved<K: Kernel> {
    config: K::Config,
    state: Option<K::State>,
}

impl<K: Kernel> Serialize for Live<K> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Saved::<K> {
            config: self.config.clone(),
            state: self.has_state().then(|| self.state()),
        }
        .serialize(s)
    }
}

impl<'de, K: Kernel> Deserialize<'de> for Live<K> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let saved = Saved::<K>::deserialize(d)?;
        Ok(Live {
            config: saved.config,
            model: None,
            pending: saved.state,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static BUILDS: AtomicUsize = AtomicUsize::new(0);

    struct Counter;
    impl Kernel for Counter {
        type Config = u32;
        type State = u64;
        type Model = u64;
        fn build(_: &u32) -> Result<u64, ModelError> {
            BUILDS.fetch_add(1, Ordering::SeqCst);
            Ok(0)
        }
        fn state(m: &u64) -> u64 {
            *m
        }
        fn restore(m: &mut u64, s: &u64) -> Result<(), ModelError> {
            *m = *s;
            Ok(())
        }
    }

    #[test]
    fn snapshots_restore_into_the_live_kernel_without_rebuilding() {
        let mut live = Live::<Counter>::new(7);
        *live.get().unwrap() = 5;
        let builds = BUILDS.load(Ordering::SeqCst);
        let snap = live.clone();
        *live.get().unwrap() = 9;
        live.clone_from(&snap);
        assert_eq!(*live.get().unwrap(), 5);
        assert_eq!(
            BUILDS.load(Ordering::SeqCst),
            builds,
            "no rebuild on restore"
        );
        // Through serde, into a fresh value: built once, state applied.
        let bytes = postcard::to_stdvec(&snap).unwrap();
        let mut fresh: Live<Counter> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(*fresh.get().unwrap(), 5);
    }
}
