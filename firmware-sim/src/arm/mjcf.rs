//! The FR3 as a MuJoCo model (MJCF) for an FCI simulator that needs one (franka-sim reads
//! `$FR3_MJCF`): the kinematic chain from the DH table of `shared::task::franka`, the FR3's joint
//! limits, and each link's mass, centre of mass and inertia as Franka publishes them in its
//! robot description (`franka_description`, FR3). Written from these facts, so the simulator
//! needs no network to fetch a model; it has no meshes and no collision geometry (an FCI
//! simulator then skips its self-collision check).

use std::fmt::Write;

use shared::task::franka::{DH, FR3, JOINTS};

/// One link's inertial parameters in its DH frame: mass (kg), centre of mass (m), and the
/// inertia about it (kg m^2): ixx, iyy, izz, ixy, ixz, iyz.
struct Inertial {
    mass: f64,
    com: [f64; 3],
    inertia: [f64; 6],
}

/// Links 0 (the base) to 7, from Franka's FR3 robot description.
const LINKS: [Inertial; JOINTS + 1] = [
    Inertial {
        mass: 2.3966,
        com: [-0.0172, 0.0004, 0.0745],
        inertia: [0.009, 0.0115, 0.0085, 0.0, 0.002, 0.0],
    },
    Inertial {
        mass: 2.9274653454,
        com: [0.0000004128, -0.0181251324, -0.0386035970],
        inertia: [
            0.023927316485107913,
            0.0224821613275756,
            0.006350098258530016,
            1.3317903455714081e-05,
            -0.00011404774918616684,
            -0.0019950320628240115,
        ],
    },
    Inertial {
        mass: 2.9355370338,
        com: [0.0031828864, -0.0743221644, 0.0088146084],
        inertia: [
            0.041938946257609425,
            0.02514514885014724,
            0.06170214472888839,
            0.00020257331521090626,
            0.004077784227179924,
            -0.0042252158006570156,
        ],
    },
    Inertial {
        mass: 2.2449013699,
        com: [0.0407015686, -0.0048200565, -0.0289730823],
        inertia: [
            0.02410142547240885,
            0.01974053266708178,
            0.019044494482244823,
            0.002404694559042109,
            -0.002856269270114313,
            -0.002104212683891874,
        ],
    },
    Inertial {
        mass: 2.6155955791,
        com: [-0.0459100965, 0.0630492960, -0.0085187868],
        inertia: [
            0.03452998321913202,
            0.028881621933049058,
            0.04125471171146641,
            0.01322552265982813,
            0.01015142998484113,
            -0.0009762833870704552,
        ],
    },
    Inertial {
        mass: 2.3271207594,
        com: [-0.0016039605, 0.0292536262, -0.0972965990],
        inertia: [
            0.051610278463662895,
            0.04787729713371481,
            0.016423625579357254,
            -0.005715173387783472,
            -0.0035673167625872135,
            0.010673985108535986,
        ],
    },
    Inertial {
        mass: 1.8170376524,
        com: [0.0597131221, -0.0410294666, -0.0101692726],
        inertia: [
            0.005412333594383447,
            0.014058329545509979,
            0.016080817924212554,
            0.006193456360285834,
            0.0014219289306117652,
            -0.0013140753741120031,
        ],
    },
    Inertial {
        mass: 0.6271432862,
        com: [0.0045225817, 0.0086261921, -0.0161633251],
        inertia: [
            0.00021092389150104718,
            0.00017718568002411474,
            5.993190599659971e-05,
            -2.433299114461931e-05,
            4.564480393778983e-05,
            8.744070223226438e-05,
        ],
    },
];

/// Reflected rotor inertia per joint, kg m^2, viscous joint damping, N m s/rad, and dry friction:
/// not in Franka's published description; the values the MuJoCo Menagerie's `fr3v2` model
/// gives joints 1 to 4 (calibrated against a real FR3), used on every joint. The armature also
/// keeps franka-sim's explicit velocity servo (up to 450 N m s/rad at a 1 ms step) stable: with
/// the Menagerie's older `fr3` value of 0.1, joints 1 and 3 (aligned at the start pose) chattered
/// at +-0.24 rad/s against each other while commanded still (`docs/franka.md`).
pub const ARMATURE: f64 = 0.195;
/// See [`ARMATURE`].
pub const DAMPING: f64 = 0.21;
/// Dry (Coulomb) joint friction, N m: see [`ARMATURE`].
pub const FRICTION_LOSS: f64 = 1.137;

/// The prefix of every joint and body name (franka-sim derives it from the first joint).
pub const PREFIX: &str = "fr3_";

/// The FR3's MJCF document.
pub fn fr3() -> String {
    let mut x = String::new();
    let _ = writeln!(x, "<mujoco model=\"fr3\">");
    let _ = writeln!(
        x,
        "  <!-- Written by `firmware-sim fr3-model`: the DH chain, the FR3's joint limits and \
         Franka's published link inertias; no meshes. -->"
    );
    let _ = writeln!(x, "  <compiler angle=\"radian\"/>");
    let _ = writeln!(x, "  <option integrator=\"implicitfast\"/>");
    let _ = writeln!(
        x,
        "  <default><joint armature=\"{ARMATURE}\" damping=\"{DAMPING}\" frictionloss=\"{FRICTION_LOSS}\"/></default>"
    );
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(x, "    <body name=\"{PREFIX}link0\">");
    inertial(&mut x, &LINKS[0], 6);
    for i in 0..JOINTS {
        let row = DH[i];
        let indent = 6 + 2 * i;
        // A modified-DH row is RotX(alpha) TransX(a) RotZ(theta) TransZ(d): the joint's body
        // sits at RotX(alpha) (a, 0, d) turned by alpha about x, and turns about its own z.
        let (s, c) = (row.alpha.sin(), row.alpha.cos());
        let pos = [row.a, -row.d * s, row.d * c];
        let quat = [(row.alpha / 2.0).cos(), (row.alpha / 2.0).sin(), 0.0, 0.0];
        let _ = writeln!(
            x,
            "{:indent$}<body name=\"{PREFIX}link{}\" pos=\"{:?} {:?} {:?}\" quat=\"{:?} {:?} {:?} {:?}\">",
            "",
            i + 1,
            pos[0],
            pos[1],
            pos[2],
            quat[0],
            quat[1],
            quat[2],
            quat[3]
        );
        let _ = writeln!(
            x,
            "{:w$}<joint name=\"{PREFIX}joint{}\" axis=\"0 0 1\" range=\"{:?} {:?}\"/>",
            "",
            i + 1,
            FR3.q_min[i],
            FR3.q_max[i],
            w = indent + 2
        );
        inertial(&mut x, &LINKS[i + 1], indent + 2);
    }
    let flange = DH[JOINTS];
    let _ = writeln!(
        x,
        "{:w$}<body name=\"{PREFIX}link8\" pos=\"0 0 {:?}\"/>",
        "",
        flange.d,
        w = 6 + 2 * JOINTS
    );
    for i in (0..JOINTS).rev() {
        let _ = writeln!(x, "{:w$}</body>", "", w = 6 + 2 * i);
    }
    let _ = writeln!(x, "    </body>");
    let _ = writeln!(x, "  </worldbody>");
    let _ = writeln!(x, "</mujoco>");
    x
}

fn inertial(x: &mut String, l: &Inertial, indent: usize) {
    let [a, b, c] = l.com;
    let [ixx, iyy, izz, ixy, ixz, iyz] = l.inertia;
    let _ = writeln!(
        x,
        "{:indent$}<inertial pos=\"{a:?} {b:?} {c:?}\" mass=\"{:?}\" fullinertia=\"{ixx:?} {iyy:?} {izz:?} {ixy:?} {ixz:?} {iyz:?}\"/>",
        "", l.mass
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_names_every_joint_with_the_fr3s_limits_and_chains_the_dh_offsets() {
        let m = fr3();
        for i in 0..JOINTS {
            let joint = format!(
                "name=\"fr3_joint{}\" axis=\"0 0 1\" range=\"{:?} {:?}\"",
                i + 1,
                FR3.q_min[i],
                FR3.q_max[i]
            );
            assert!(m.contains(&joint), "{joint}");
        }
        for link in 0..=8 {
            assert_eq!(
                m.matches(&format!("name=\"fr3_link{link}\"")).count(),
                1,
                "link {link}"
            );
        }
        // Joint 3's body: d3 = 0.316 along the parent's -y (alpha2 = +pi/2).
        assert!(m.contains("name=\"fr3_link3\" pos=\"0.0 -0.316 "), "{m}");
        // Joint 4's: a3 = 0.0825 along x.
        assert!(m.contains("name=\"fr3_link4\" pos=\"0.0825 "), "{m}");
        assert!(m.contains("name=\"fr3_link8\" pos=\"0 0 0.107\""));
        assert_eq!(m.matches("<body").count(), m.matches("</body>").count() + 1);
        // Every mass positive, every inertia positive definite on its diagonal.
        for l in &LINKS {
            assert!(l.mass > 0.0 && l.inertia[..3].iter().all(|&v| v > 0.0));
        }
    }
}
