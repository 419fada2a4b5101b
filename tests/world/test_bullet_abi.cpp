// The Bullet headers and the linked Bullet libraries agree on double precision (FACTS.md:
// double headers against the float libraries link silently and return garbage).
#include <btBulletCollisionCommon.h>
#include <gtest/gtest.h>

TEST(BulletAbi, ScalarIsDouble) { EXPECT_EQ(sizeof(btScalar), 8u); }

TEST(BulletAbi, RealRayQueryHitsTheRightPlace) {
  // One big triangle in the plane z = 2; a ray straight up from the origin.
  btScalar verts[9] = {-10, -10, 2, 10, -10, 2, 0, 10, 2};
  int idx[3] = {0, 1, 2};
  btTriangleIndexVertexArray iva(1, idx, 3 * sizeof(int), 3, verts, 3 * sizeof(btScalar));
  btBvhTriangleMeshShape shape(&iva, true, true);
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btCollisionWorld world(&dispatcher, &broadphase, &config);
  btCollisionObject obj;
  obj.setCollisionShape(&shape);
  world.addCollisionObject(&obj);
  world.updateAabbs();
  const btVector3 from(0.125, 0.25, 0), to(0.125, 0.25, 10);
  btCollisionWorld::ClosestRayResultCallback cb(from, to);
  world.rayTest(from, to, cb);
  ASSERT_TRUE(cb.hasHit());
  EXPECT_NEAR(cb.m_closestHitFraction, 0.2, 1e-12);
  EXPECT_NEAR(cb.m_hitPointWorld.z(), 2.0, 1e-12);
  EXPECT_NEAR(cb.m_hitPointWorld.x(), 0.125, 1e-12);
  EXPECT_NEAR(std::abs(cb.m_hitNormalWorld.z()), 1.0, 1e-12);
  world.removeCollisionObject(&obj);
}
