//! Every message type our nodes subscribe to, decoded from hostile bytes as a ros2-client
//! subscription decodes them (rustdds's CDR adapter) (issue #10): random bytes, valid
//! samples with random bytes flipped, and sequence lengths set to 2³² − 1. Decoding must
//! give a value or an error, never a panic or an allocation abort. Prints the count.

use bytes::Bytes;
use rustdds::no_key::{DeserializerAdapter, SerializerAdapter};
use rustdds::{CDRDeserializerAdapter, CDRSerializerAdapter, SerializedPayload};
use serde::{Serialize, de::DeserializeOwned};

use epuck_interfaces::msg::epuck::{
    NeighbourReading, Observation, ParticleState, SearchParameters, SwarmStatus, UnresponsiveRobots,
};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::sensor_msgs::Illuminance;

fn to_wire<T: Serialize>(value: &T) -> Vec<u8> {
    let body = CDRSerializerAdapter::<T>::to_bytes(value).expect("CDR serialisation");
    let payload =
        SerializedPayload::new_from_bytes(CDRSerializerAdapter::<T>::output_encoding(), body);
    Bytes::from(payload).to_vec()
}

fn decode<T: DeserializeOwned>(wire: &[u8]) -> bool {
    let Ok(payload) = SerializedPayload::from_bytes(&Bytes::copy_from_slice(wire)) else {
        return false;
    };
    let encoding = payload.representation_identifier;
    if !CDRDeserializerAdapter::<T>::supported_encodings().contains(&encoding) {
        return false;
    }
    <CDRDeserializerAdapter<T> as DeserializerAdapter<T>>::from_bytes(&payload.value, encoding)
        .is_ok()
}

/// A small deterministic generator (the test must not depend on a seed it does not print).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
}

/// Random and mutated inputs for one type; returns (tried, decoded).
fn hammer<T: Serialize + DeserializeOwned>(sample: &T, rng: &mut Lcg) -> (usize, usize) {
    let valid = to_wire(sample);
    assert!(decode::<T>(&valid), "the valid sample decodes");
    let (mut tried, mut decoded) = (0, 0);
    let mut try_one = |wire: &[u8]| {
        tried += 1;
        decoded += usize::from(decode::<T>(wire));
    };
    for _ in 0..2000 {
        // Random bytes behind a valid encapsulation header.
        let len = (rng.next() % 300) as usize;
        let mut wire = valid[..4].to_vec();
        wire.extend((0..len).map(|_| rng.next() as u8));
        try_one(&wire);
        // The valid sample with a few bytes changed, or cut short.
        let mut wire = valid.clone();
        for _ in 0..1 + rng.next() % 4 {
            let k = 4 + (rng.next() as usize) % (wire.len() - 4);
            wire[k] = rng.next() as u8;
        }
        try_one(&wire);
        let cut = 4 + (rng.next() as usize) % (valid.len() - 4);
        try_one(&valid[..cut]);
    }
    // Every aligned 4-byte word set to 0xFFFFFFFF in turn: a sequence or string length of
    // 2³² − 1 wherever one is.
    for k in (4..valid.len().saturating_sub(3)).step_by(4) {
        let mut wire = valid.clone();
        wire[k..k + 4].copy_from_slice(&[0xff; 4]);
        try_one(&wire);
    }
    (tried, decoded)
}

#[test]
fn hostile_bytes_never_panic_in_any_subscribed_type() {
    let mut rng = Lcg(0x5eed);
    let reading = NeighbourReading {
        robot_id: 3,
        range_m: 0.5,
        bearing_rad: 1.0,
        intensity: 40.0,
        best_x_m: 1.5,
        best_y_m: 2.5,
        best_intensity: 60.0,
    };
    let observation = Observation {
        neighbours: vec![reading; 3],
        ..Observation::default()
    };
    let state = ParticleState {
        robot_id: 1,
        iteration: 2,
        personal_best: vec![0.1, 0.2, 0.3, 0.4],
        personal_best_fitness: 0.5,
        personal_best_evaluations: 2,
        personal_best_evaluation_fitness: 0.4,
        position_fitness: 0.3,
        evaluated_position: vec![0.5; 4],
        rejected_samples: 0,
    };
    let mut total = 0;
    for (name, (tried, decoded)) in [
        ("Observation", hammer(&observation, &mut rng)),
        ("ParticleState", hammer(&state, &mut rng)),
        (
            "SearchParameters",
            hammer(&SearchParameters::default(), &mut rng),
        ),
        ("SwarmStatus", hammer(&SwarmStatus::default(), &mut rng)),
        (
            "UnresponsiveRobots",
            hammer(
                &UnresponsiveRobots {
                    robots: vec![1, 2],
                    ..Default::default()
                },
                &mut rng,
            ),
        ),
        ("Twist", hammer(&Twist::default(), &mut rng)),
        ("Illuminance", hammer(&Illuminance::default(), &mut rng)),
    ] {
        println!("{name}: {tried} inputs, {decoded} decoded");
        total += tried;
    }
    println!("{total} hostile inputs decoded or refused, none panicked");
    assert!(total > 30_000);
}
